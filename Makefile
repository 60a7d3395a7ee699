# migumi — the two set-up commands: `make demo` and `make test`.
JOBS ?= $(shell nproc 2>/dev/null || echo 2)
BUILD ?= build
ASAN_BUILD ?= build-asan

.PHONY: all deps build demo test gallery bench fuzz clean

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

gallery: build
	@./$(BUILD)/migumi gallery joints -o docs/joints

bench: deps
	@cmake -S . -B $(BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Release -DBUILD_TESTING=OFF >/dev/null
	@cmake --build $(BUILD) -j $(JOBS)

# libFuzzer harnesses of the parsers (clang); FUZZ_SECONDS each, seeded from the repo.
FUZZ_SECONDS ?= 60
fuzz: deps
	@CC=clang cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DMIGUMI_FUZZ=ON -DBUILD_TESTING=OFF >/dev/null
	@cmake --build build-fuzz -j $(JOBS) --target fuzz_mxg fuzz_json
	@rm -rf build-fuzz/corpus && mkdir -p build-fuzz/corpus/mxg build-fuzz/corpus/json
	@cp tests/examples/*.mxg tests/bad/*.mxg joints/*.mxg build-fuzz/corpus/mxg/
	@cp ../shared/reference-projects/*.json build-fuzz/corpus/json/ 2>/dev/null || true
	./build-fuzz/fuzz_mxg -max_total_time=$(FUZZ_SECONDS) -max_len=65536 build-fuzz/corpus/mxg
	./build-fuzz/fuzz_json -max_total_time=$(FUZZ_SECONDS) -max_len=65536 build-fuzz/corpus/json

clean:
	rm -rf $(BUILD) $(ASAN_BUILD) build-fuzz out
