# pcanbnn — top-level Makefile.
#
# Targets: all (library, CLI, tests, benchmarks), test, bench, demo, model, deps, install, clean.
# Knobs:   DEBUG=1                     -O0 -g
#          SANITIZE=address,undefined  sanitizer build (its own folder, build-address-undefined/)
#          SANITIZE=thread             idem (build-thread/)
#          NO_OPENCL=1                 host backend only (no OpenCL headers or loader needed)
#          V=1                         show full commands
#          ARCH=-march=native          target CPU flags (set ARCH= for a portable build)
#          PREFIX=/usr/local           for install
#          ONLY="src/core src/capi ..."   build the library from those folders only (module work)
#
# Layout: every src/**/*.c and src/**/*.cpp goes into the library; tests/test_*.c are one cmocka program each;
# bench/bench_X.c is the benchmark $(BUILD)/bench_X, linked with its parts bench/X_*.c and bench/common*.c; cli/pcanbnn.c + cli/cmd_*.c is the CLI
# (each cmd_NAME.c defines `const cli_command_t cli_cmd_NAME`, collected into a generated table).
# Extra rules from other modules live in mk/*.mk.

comma := ,
# Build in parallel on all cores unless the caller chose -j.
ifeq ($(findstring j,$(firstword -$(MAKEFLAGS)))$(filter -j%,$(MAKEFLAGS)),)
MAKEFLAGS += -j$(shell nproc 2>/dev/null || echo 2)
endif
SONAME_MAJOR := 0
VERSION := 0.1.0

ifneq ($(SANITIZE),)
BUILD ?= build-$(subst $(comma),-,$(SANITIZE))
else
BUILD ?= build
endif

PREFIX ?= /usr/local
CC ?= gcc
CXX ?= g++
ifeq ($(origin CC),default)
CC := gcc
endif
ifeq ($(origin CXX),default)
CXX := g++
endif
ARCH ?= -march=native

ifeq ($(V),1)
Q :=
else
Q := @
endif

ifeq ($(DEBUG),1)
OPT := -O0 -g
else
OPT := -O3 -g1
endif

WARN := -Wall -Wextra -Wno-unused-parameter
COMMON := $(OPT) $(ARCH) -fPIC -fopenmp -fvisibility=hidden -DPCANBNN_BUILDING -Iinclude -Isrc -I$(BUILD)/gen \
          $(WARN) -MMD -MP
ifneq ($(SANITIZE),)
COMMON += -fsanitize=$(SANITIZE) -fno-omit-frame-pointer
SAN_LD := -fsanitize=$(SANITIZE)
endif
ifeq ($(NO_OPENCL),1)
COMMON += -DPCANBNN_NO_OPENCL
endif

# Package flags come from $(BUILD)/config.mk, written after `make deps` (so a fresh machine installs first).
NODEPS_GOALS := clean deps help distclean
ifeq ($(filter-out $(NODEPS_GOALS),$(or $(MAKECMDGOALS),all)),)
else
-include $(BUILD)/config.mk
endif

CFLAGS_ALL := -std=c11 $(COMMON) $(PKG_CFLAGS) $(CFLAGS)
CXXFLAGS_ALL := -std=c++17 $(COMMON) $(PKG_CXXFLAGS) $(CXXFLAGS)
LDLIBS_ALL := $(PKG_LIBS) -lgomp -lpthread -lm -ldl $(LDLIBS)

LIB_C := $(sort $(shell find src -name '*.c'))
LIB_CXX := $(sort $(shell find src -name '*.cpp'))
ifeq ($(NO_OPENCL),1)
LIB_C := $(filter-out src/cl/%,$(LIB_C))
endif
# ONLY="src/core src/capi src/dataset" limits the library to those folders (for working on one module while
# others are in progress); src/core and src/capi/error.c are always needed.
ifneq ($(ONLY),)
LIB_C := $(filter $(addsuffix /%,$(ONLY)),$(LIB_C))
LIB_CXX := $(filter $(addsuffix /%,$(ONLY)),$(LIB_CXX))
endif
KERNELS := $(sort $(wildcard kernels/*.cl))
GEN_KERNELS := $(BUILD)/gen/kernels_embedded.c

LIB_OBJ := $(LIB_C:%.c=$(BUILD)/obj/%.o) $(LIB_CXX:%.cpp=$(BUILD)/obj/%.o)
ifneq ($(NO_OPENCL),1)
LIB_OBJ += $(BUILD)/obj/gen/kernels_embedded.o
endif

CLI_SRC := cli/pcanbnn.c $(sort $(wildcard cli/cmd_*.c)) $(filter-out cli/pcanbnn.c cli/cmd_%,$(wildcard cli/*.c))
CLI_CMDS := $(patsubst cli/cmd_%.c,%,$(sort $(wildcard cli/cmd_*.c)))
CLI_OBJ := $(CLI_SRC:%.c=$(BUILD)/obj/%.o)

TEST_SRC := $(sort $(wildcard tests/test_*.c))
TEST_BIN := $(TEST_SRC:tests/%.c=$(BUILD)/tests/%)
TEST_SUPPORT := $(filter-out $(TEST_SRC),$(wildcard tests/*.c))
TEST_SUPPORT_OBJ := $(TEST_SUPPORT:%.c=$(BUILD)/obj/%.o)

BENCH_MAIN := $(sort $(wildcard bench/bench_*.c))
BENCH_BIN := $(BENCH_MAIN:bench/%.c=$(BUILD)/%)
# bench/common*.c: support linked into every benchmark
BENCH_COMMON_OBJ := $(patsubst %.c,$(BUILD)/obj/%.o,$(sort $(wildcard bench/common*.c)))

LIB_SO := $(BUILD)/libpcanbnn.so
LIB_A := $(BUILD)/libpcanbnn.a
CLI := $(BUILD)/pcanbnn

DEPS_STAMP := $(BUILD)/.deps-ok

.PHONY: all lib cli tests benches test bench demo deps install clean help
.DEFAULT_GOAL := all

all: lib cli tests benches
lib: $(LIB_SO) $(LIB_A)
cli: $(CLI)
tests: $(TEST_BIN)
benches: $(BENCH_BIN)

help:
	@sed -n '2,15p' Makefile

# ---- dependencies -------------------------------------------------------------------------------------
deps:
	$(Q)NO_OPENCL=$(NO_OPENCL) sh tools/deps.sh
	$(Q)mkdir -p $(BUILD) && touch $(DEPS_STAMP)

$(DEPS_STAMP): tools/deps.sh
	$(Q)NO_OPENCL=$(NO_OPENCL) sh tools/deps.sh
	$(Q)mkdir -p $(BUILD) && touch $@

$(BUILD)/config.mk: $(DEPS_STAMP) tools/config.sh
	$(Q)NO_OPENCL=$(NO_OPENCL) sh tools/config.sh > $@.tmp && mv $@.tmp $@

# ---- library ------------------------------------------------------------------------------------------
$(GEN_KERNELS): $(KERNELS) tools/embed_kernels.sh
	@mkdir -p $(dir $@)
	$(Q)sh tools/embed_kernels.sh $(KERNELS) > $@.tmp && mv $@.tmp $@

$(BUILD)/gen/cli_commands.h: Makefile $(wildcard cli/cmd_*.c)
	@mkdir -p $(dir $@)
	$(Q){ for c in $(CLI_CMDS); do echo "extern const cli_command_t cli_cmd_$$c;"; done; \
	  echo "#define CLI_COMMAND_TABLE \\"; \
	  for c in $(CLI_CMDS); do echo "    &cli_cmd_$$c, \\"; done; echo ""; } > $@

$(BUILD)/obj/%.o: %.c $(BUILD)/config.mk
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  CC      $<")
	$(Q)$(CC) $(CFLAGS_ALL) -c $< -o $@

$(BUILD)/obj/%.o: %.cpp $(BUILD)/config.mk
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  CXX     $<")
	$(Q)$(CXX) $(CXXFLAGS_ALL) -c $< -o $@

# benches include <cblas.h> (OpenBLAS is their reference, never the library's)
$(BUILD)/obj/bench/%.o: CFLAGS_ALL += $(BENCH_CFLAGS)

$(BUILD)/obj/gen/kernels_embedded.o: $(GEN_KERNELS) $(BUILD)/config.mk
	@mkdir -p $(dir $@)
	$(Q)$(CC) $(CFLAGS_ALL) -c $< -o $@

$(BUILD)/obj/cli/pcanbnn.o: $(BUILD)/gen/cli_commands.h

# Exports: exactly the names in tests/exports/*.txt (C++ template instances and OpenMP's named critical sections
# would otherwise leak out of the C++ adapters as weak/common symbols).
$(BUILD)/exports.map: $(wildcard tests/exports/*.txt)
	@mkdir -p $(dir $@)
	$(Q){ echo "{ global:"; cat tests/exports/*.txt | sed 's/#.*//; s/[[:space:]]//g' | grep -v '^$$' | \
	  sed 's/$$/;/'; echo "local: *; };"; } > $@

$(LIB_SO): $(LIB_OBJ) $(BUILD)/exports.map
	@$(if $(Q),echo "  LD      $@")
	$(Q)$(CXX) -shared -Wl,-soname,libpcanbnn.so.$(SONAME_MAJOR) -Wl,--version-script,$(BUILD)/exports.map \
	    -o $@.$(VERSION) $(LIB_OBJ) $(SAN_LD) -fopenmp $(LDLIBS_ALL)
	$(Q)ln -sf libpcanbnn.so.$(VERSION) $@.$(SONAME_MAJOR)
	$(Q)ln -sf libpcanbnn.so.$(VERSION) $@

$(LIB_A): $(LIB_OBJ)
	@$(if $(Q),echo "  AR      $@")
	$(Q)rm -f $@ && ar rcs $@ $(LIB_OBJ)

$(CLI): $(CLI_OBJ) $(LIB_A)
	@$(if $(Q),echo "  LD      $@")
	$(Q)$(CXX) -o $@ $(CLI_OBJ) $(LIB_A) $(SAN_LD) -fopenmp $(LDLIBS_ALL)

# ---- tests and benchmarks (linked statically, so they can reach internal functions) ---------------------
$(BUILD)/tests/%: $(BUILD)/obj/tests/%.o $(TEST_SUPPORT_OBJ) $(LIB_A)
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  LD      $@")
	$(Q)$(CXX) -o $@ $< $(TEST_SUPPORT_OBJ) $(LIB_A) $(SAN_LD) -fopenmp $(LDLIBS_ALL) $(TEST_LIBS)

.SECONDEXPANSION:
# keep object files of tests and benches (make would delete them as intermediates)
.SECONDARY:
# (no '%' inside the $$ functions: make would substitute the stem into it)
$(BUILD)/bench_%: $(BUILD)/obj/bench/bench_%.o $$(subst .c,.o,$$(addprefix $(BUILD)/obj/,$$(wildcard bench/$$*_*.c))) \
                        $(BENCH_COMMON_OBJ) $(LIB_A)
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  LD      $@")
	$(Q)$(CXX) -o $@ $(filter %.o,$^) $(LIB_A) $(SAN_LD) -fopenmp $(LDLIBS_ALL) $(BENCH_LIBS)

# ---- running ------------------------------------------------------------------------------------------
test: all
	$(Q)BUILD=$(BUILD) SAN_LD="$(SAN_LD)" sh tests/run_tests.sh $(TEST_BIN)

# every benchmark, quick by default: `make bench BENCH_ARGS=` for the full runs, BENCH_ARGS=--json for JSON
BENCH_ARGS ?= --quick
bench: all
	$(Q)for b in $(BENCH_BIN); do echo "== $$b $(BENCH_ARGS)"; $$b $(BENCH_ARGS) || exit 1; done

install: lib cli
	install -d $(DESTDIR)$(PREFIX)/include $(DESTDIR)$(PREFIX)/lib $(DESTDIR)$(PREFIX)/bin \
	    $(DESTDIR)$(PREFIX)/lib/pkgconfig
	install -m 644 include/pcanbnn.h $(DESTDIR)$(PREFIX)/include/
	install -m 755 $(LIB_SO).$(VERSION) $(DESTDIR)$(PREFIX)/lib/
	ln -sf libpcanbnn.so.$(VERSION) $(DESTDIR)$(PREFIX)/lib/libpcanbnn.so.$(SONAME_MAJOR)
	ln -sf libpcanbnn.so.$(VERSION) $(DESTDIR)$(PREFIX)/lib/libpcanbnn.so
	install -m 644 $(LIB_A) $(DESTDIR)$(PREFIX)/lib/
	install -m 755 $(CLI) $(DESTDIR)$(PREFIX)/bin/
	sed -e 's|@PREFIX@|$(PREFIX)|g' -e 's|@VERSION@|$(VERSION)|g' -e 's|@LIBS@|$(PKG_LIBS)|g' \
	    pcanbnn.pc.in > $(DESTDIR)$(PREFIX)/lib/pkgconfig/pcanbnn.pc

clean:
	rm -rf build build-*

-include $(shell find $(BUILD)/obj -name '*.d' 2>/dev/null)
-include $(sort $(wildcard mk/*.mk))
