# migumi — the two set-up commands: `make demo` and `make test`.
JOBS ?= $(shell nproc 2>/dev/null || echo 2)
BUILD ?= build
ASAN_BUILD ?= build-asan

.PHONY: all deps build demo test gallery bench fuzz fuzz-build fuzz-run fuzz-ci clean

all: build

deps:
	@bash scripts/install-deps

build: deps
	@cmake -S . -B $(BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Release -DBUILD_TESTING=OFF >/dev/null
	@cmake --build $(BUILD) -j $(JOBS)

# Builds, then runs the main job on the bundled joint and says where the outputs are.
demo: build
	@./$(BUILD)/migumi demo -o out

# Builds with AddressSanitizer + UBSan in a separate folder and runs the whole suite.
test: deps
	@cmake -S . -B $(ASAN_BUILD) -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DMIGUMI_SANITIZE=ON -DBUILD_TESTING=ON >/dev/null
	@cmake --build $(ASAN_BUILD) -j $(JOBS)
	@cd $(ASAN_BUILD) && ctest --output-on-failure -j $(JOBS)
	@$(MAKE) --no-print-directory fuzz-ci

gallery: build
	@./$(BUILD)/migumi gallery joints -o docs/joints

bench: deps
	@cmake -S . -B $(BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Release -DBUILD_TESTING=OFF >/dev/null
	@cmake --build $(BUILD) -j $(JOBS)

# libFuzzer harnesses: every fuzz/fuzz_*.c (by glob), each run FUZZ_SECONDS on a corpus
# seeded from repository files only: the files its "fuzz-seeds:" comment names (default:
# the .mxg files), with the extra libFuzzer options its "fuzz-flags:" comment names.
# Crashes, leaks, timeouts (FUZZ_TIMEOUT s per input, wall clock, so loose for loaded
# machines) and memory past FUZZ_RSS_MB fail the target; reproducers go to
# build-fuzz/artifacts/.
FUZZ_SECONDS ?= 60
FUZZ_TIMEOUT ?= 30
FUZZ_RSS_MB ?= 1024
FUZZ_BUILD ?= build-fuzz
FUZZERS := $(patsubst fuzz/%.c,%,$(wildcard fuzz/fuzz_*.c))
FUZZ_DEFAULT_SEEDS := joints/*.mxg tests/examples/*.mxg tests/bad/*.mxg tests/data/reliability/*.mxg

fuzz: deps fuzz-run

fuzz-build:
	@CC=clang cmake -S . -B $(FUZZ_BUILD) -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DMIGUMI_FUZZ=ON -DBUILD_TESTING=OFF >/dev/null
	@cmake --build $(FUZZ_BUILD) -j $(JOBS) --target $(FUZZERS)

fuzz-run: fuzz-build
	@mkdir -p $(FUZZ_BUILD)/artifacts
	@set -e; for f in $(FUZZERS); do \
	  seeds=$$(sed -n 's/.*fuzz-seeds: *//p' fuzz/$$f.c | head -n 1); \
	  [ -n "$$seeds" ] || seeds="$(FUZZ_DEFAULT_SEEDS)"; \
	  flags=$$(sed -n 's/.*fuzz-flags: *//p' fuzz/$$f.c | head -n 1); \
	  rm -rf $(FUZZ_BUILD)/corpus/$$f && mkdir -p $(FUZZ_BUILD)/corpus/$$f; \
	  for g in $$seeds; do for x in $$g; do [ -f "$$x" ] && cp "$$x" $(FUZZ_BUILD)/corpus/$$f/; done; done; \
	  echo "fuzz: $$f for $(FUZZ_SECONDS) s on $$(ls $(FUZZ_BUILD)/corpus/$$f | wc -l) seeds"; \
	  ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 OMP_NUM_THREADS=1 \
	  ./$(FUZZ_BUILD)/$$f -max_total_time=$(FUZZ_SECONDS) -timeout=$(FUZZ_TIMEOUT) -rss_limit_mb=$(FUZZ_RSS_MB) \
	    -max_len=65536 -print_final_stats=1 $$flags -artifact_prefix=$(FUZZ_BUILD)/artifacts/$$f- \
	    $(FUZZ_BUILD)/corpus/$$f 2>$(FUZZ_BUILD)/$$f.log || { tail -n 60 $(FUZZ_BUILD)/$$f.log; exit 1; }; \
	  grep -E '^stat::number_of_executed_units|^stat::peak_rss_mb' $(FUZZ_BUILD)/$$f.log | tr '\n' ' '; echo; \
	done

# The short fuzzing run of `make test` (CI): FUZZ_CI_SECONDS per harness, skipped with a
# note when clang is missing.
FUZZ_CI_SECONDS ?= 15
fuzz-ci:
	@if command -v clang >/dev/null 2>&1; then \
	  $(MAKE) --no-print-directory fuzz-run FUZZ_SECONDS=$(FUZZ_CI_SECONDS); \
	else echo "fuzz: clang not found, fuzzing skipped (scripts/install-deps installs it)"; fi

clean:
	rm -rf $(BUILD) $(ASAN_BUILD) build-fuzz out
