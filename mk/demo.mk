# demo.mk — `make demo`: the main job on the built-in default. Renders the medium synthetic campus
# (3 traversals × ~150 views, 640×480, with true view overlap), then runs the paper's evaluation on it with the
# default model (EfficientNet-Lite0): VFC difficulty, bands, all methods, report.md + CSV/JSON + PNG plots.
# Outputs go to $(DEMO_DIR) (ignored by git); the campus is rendered once and reused by later runs (rendered again
# when it was made by another world generator: generator 2 is the world-unique campus, repetition LOW).

DEMO_DIR ?= demo-out
DEMO_PRESET ?= medium
DEMO_SEED ?= 1
DEMO_ARGS ?=

.PHONY: demo

demo: all model
	@mkdir -p $(DEMO_DIR)
	$(Q)if [ ! -f $(DEMO_DIR)/campus-$(DEMO_PRESET)-$(DEMO_SEED)/poses.csv ] || \
	    ! grep -q '"generator": 2,' $(DEMO_DIR)/campus-$(DEMO_PRESET)-$(DEMO_SEED)/world.json 2>/dev/null; then \
	    rm -f $(DEMO_DIR)/report/overlaps.tsv; \
	    $(BUILD)/pcanbnn synth --out $(DEMO_DIR)/campus-$(DEMO_PRESET)-$(DEMO_SEED) --preset $(DEMO_PRESET) \
	        --seed $(DEMO_SEED) || exit 1; \
	fi
	$(Q)$(BUILD)/pcanbnn eval --dataset $(DEMO_DIR)/campus-$(DEMO_PRESET)-$(DEMO_SEED) --model efficientnet-lite0 \
	    --out $(DEMO_DIR)/report $(DEMO_ARGS)
	@echo "demo: report in $(DEMO_DIR)/report/report.md, plots in $(DEMO_DIR)/report/*.png"
