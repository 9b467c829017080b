# scenelabel: the two set-up commands are `make demo` and `make test`.
BUILD ?= build
ASAN_BUILD ?= build-asan
JOBS ?= $(shell nproc)
DEMO ?= demo-out
SCENELABEL = $(BUILD)/bin/scenelabel
# Long accuracy runs (hundreds of frames through integrate) that `make test` covers; under the
# sanitizers they would take tens of minutes. StudioE2E drives a real window through Mesa's
# llvmpipe, which the sanitizers do not instrument; the studio's logic (studio_test) runs in both.
# The integrate kill test re-runs integrate four times (the same kill points are covered under
# the sanitizers by the label and studio kill tests). The Slurm test runs the same run-task the
# batch tests run under the sanitizers, on a cluster of its own; the killed-runner batch test
# repeats the pipeline the other batch test runs, and so does the lock and config test for its
# errors (the config parser itself runs under the sanitizers in batch_test). The thin-part test
# is an accuracy run at 960x720 (the colour snap it measures runs under the sanitizers in
# labels_test and in every label e2e test). Everything else runs in both suites.
SANITIZE_SKIP = ^(IntegrateAccuracyE2E|RealRecon|StudioE2E|SlurmE2E|LabelThinPart)\.|^KillE2E\.IntegrateKilled|^BatchE2E\.(AKilledRunner|OneBatchAtATime)

FUZZ_SECONDS ?= 60

.PHONY: all deps build test demo bench format format-check lint fuzz sanitize-test clean

all: build

deps:
	@bash scripts/install-deps.sh

$(BUILD)/build.ninja:
	cmake -S . -B $(BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Release

build: deps $(BUILD)/build.ninja
	cmake --build $(BUILD) -j $(JOBS)

test: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS)

demo: build
	@bash scripts/demo.sh $(SCENELABEL) $(DEMO)

bench: build
	@bash bench/run.sh $(SCENELABEL)
	@bash bench/integrate.sh $(SCENELABEL)
	@bash bench/label.sh $(SCENELABEL)
	@bash bench/label_speed.sh $(SCENELABEL)
	@bash bench/label_accuracy.sh $(SCENELABEL) all
	@bash bench/label_thin.sh $(SCENELABEL) all
	@bash bench/studio.sh $(SCENELABEL)
	@bash bench/studio_efficiency.sh $(SCENELABEL) test
	@bash bench/batch.sh $(SCENELABEL)

format:
	clang-format -i $$(git ls-files '*.cc' '*.h')

# Fails on any file clang-format would change (.clang-format: Google, 100 columns).
format-check: deps
	clang-format --dry-run --Werror $$(git ls-files '*.cc' '*.h')

# clang-tidy with the curated checks of .clang-tidy, warnings as errors, over the compile
# database of the Release build (the toolkit's sources; unit tests are left out), both cores.
lint: build
	run-clang-tidy -p $(BUILD) -j $(JOBS) -quiet '^(?!.*_test\.cc$$)$(CURDIR)/src/.*\.cc$$'

# libFuzzer on every parser of user files, FUZZ_SECONDS each (scripts/fuzz.sh).
fuzz: deps
	@bash scripts/fuzz.sh $(FUZZ_SECONDS)

# -O1 with line tables only (-g1) compiles in half the time of RelWithDebInfo's -O2 -g under
# ASan + UBSan (frame_labeler.cc: 23 s against 48 s) and still gives file:line in every report.
sanitize-test: deps
	cmake -S . -B $(ASAN_BUILD) -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSCENELABEL_SANITIZE=ON \
		-DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG"
	cmake --build $(ASAN_BUILD) -j $(JOBS)
	cd $(ASAN_BUILD) && ASAN_OPTIONS=detect_leaks=0:abort_on_error=0 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
		ctest --output-on-failure -j $(JOBS) -E '$(SANITIZE_SKIP)'

clean:
	rm -rf $(BUILD) $(ASAN_BUILD) build-fuzz
