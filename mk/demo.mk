# demo.mk — `make demo`: the main job on the built-in default. Renders the medium synthetic campus
# (3 traversals × ~150 views, 640×480, with true view overlap), then runs the paper's evaluation on it with the
# default model (EfficientNet-Lite0): VFC difficulty, bands, all methods, report.md + CSV/JSON + PNG plots.
# Outputs go to $(DEMO_DIR) (ignored by git); the campus is rendered once and reused by later runs.

DEMO_DIR ?= demo-out
DEMO_PRESET ?= medium
DEMO_SEED ?= 1
DEMO_ARGS ?=

.PHONY: demo

demo: all model
	@mkdir -p $(DEMO_DIR)
	$(Q)if [ ! -f $(DEMO_DIR)/campus-$(DEMO_PRESET)-$(DEMO_SEED)/poses.csv ]; then \
	    $(BUILD)/pcanbnn synth --out $(DEMO_DIR)/campus-$(DEMO_PRESET)-$(DEMO_SEED) --preset $(DEMO_PRESET) \
	        --seed $(DEMO_SEED); \
	fi
	$(Q)$(BUILD)/pcanbnn eval --dataset $(DEMO_DIR)/campus-$(DEMO_PRESET)-$(DEMO_SEED) --model efficientnet-lite0 \
	    --out $(DEMO_DIR)/report $(DEMO_ARGS)
	@echo "demo: report in $(DEMO_DIR)/report/report.md, plots in $(DEMO_DIR)/report/*.png"
