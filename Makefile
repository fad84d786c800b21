# cranetwin: the two set-up commands of the README, and their helpers.
# Each target installs what it needs that is missing, then calls cargo.

SHELL := /bin/bash
CARGO ?= cargo
# Debian packages the build, tests and demo need (checked with dpkg-query).
# mesa-vulkan-drivers: lavapipe, the software Vulkan adapter for rendering without a GPU;
# ffmpeg: the clip's MP4.
APT_PACKAGES ?= pkg-config libudev-dev mesa-vulkan-drivers libvulkan1 ffmpeg python3 python3-pip xvfb xauth
OUT ?= out

.PHONY: demo test lint bench deps python-deps fmu-win64

# The main job: run the default scene and write its outputs to $(OUT)/.
demo: deps
	$(CARGO) build --release --locked
	mkdir -p $(OUT)
	./target/release/cranetwin run scenes/default.toml --signals $(OUT)/default.csv --plots $(OUT)/plots \
	  --frames $(OUT)/frames --video $(OUT)/default.mp4 --mcap $(OUT)/default.mcap
	@echo "demo outputs are in $(OUT)/: video $(OUT)/default.mp4, frames $(OUT)/frames/, signals $(OUT)/default.csv, plots $(OUT)/plots/, recording $(OUT)/default.mcap (Foxglove)"

# The whole test suite, lints included.
# Clippy runs as the compiler of the workspace's own crates while the test targets build
# (RUSTC_WORKSPACE_WRAPPER and CLIPPY_ARGS, the mechanism `cargo clippy` itself uses), so the
# lints cost no second pass over the dependencies; `cargo test` after it, under the same
# wrapper, compiles nothing again. The FMU's library (the fmu tests load it) is built in the
# same invocation as the test targets, so both see one feature set.
LINT_ENV := RUSTC_WORKSPACE_WRAPPER=clippy-driver CLIPPY_ARGS=-D__CLIPPY_HACKERY__warnings__CLIPPY_HACKERY__
test: deps python-deps
	$(CARGO) fmt --check
	$(LINT_ENV) $(CARGO) build --locked --workspace --all-targets
	$(LINT_ENV) $(CARGO) test --locked

# The lints alone (what `make test` checks while it builds).
lint: deps
	$(CARGO) fmt --check
	$(CARGO) clippy --locked --workspace --all-targets -- -D warnings

bench: deps
	$(CARGO) bench --locked

# The FMU with its Windows binary beside the Linux one (TwinCAT, Simulink and Dymola users
# are on Windows): binaries/win64/cranetwin_fmu.dll cross-built with mingw-w64, then the
# FMU smoke-tested: a minimal C importer under wine against fmpy on the Linux binary
# (tests/fmu/win64_smoke.py). Not part of `make test`: a second release build of the twin.
WIN64_TARGET := x86_64-pc-windows-gnu
fmu-win64: deps python-deps
	@$(MAKE) --no-print-directory deps APT_PACKAGES="gcc-mingw-w64-x86-64 wine64"
	@rustup target list --installed 2>/dev/null | grep -qx $(WIN64_TARGET) || rustup target add $(WIN64_TARGET)
	$(CARGO) build --release --locked -p cranetwin-fmu --target $(WIN64_TARGET)
	$(CARGO) build --release --locked -p cranetwin-fmu -p cranetwin
	mkdir -p $(OUT)
	./target/release/cranetwin fmu scenes/default.toml -o $(OUT)/crane.fmu
	python3 tests/fmu/win64_smoke.py $(OUT)/crane.fmu

# The Python packages of the tests: the client example's iceoryx2 (same version as the
# crate), fmpy and OSP's libcosimpy, the independent FMI importers the FMU is validated with,
# pyads, whose ADS test server is the PLC the ADS link is tested against, pythonfmu,
# which builds the controller FMU the OSP group connection is tested with, and mcap with
# jsonschema, the reference reader and the schema validator the recordings are checked with.
PYTHON_PACKAGES ?= iceoryx2==0.10.0 fmpy==0.3.32 libcosimpy==0.0.6 pyads==3.6.0 pythonfmu==0.7.0 mcap==1.6.0 jsonschema==4.26.0 asyncua==2.1.0
python-deps:
	@python3 -c "import iceoryx2, fmpy, libcosimpy, pyads, pythonfmu, mcap, jsonschema, asyncua" 2>/dev/null || python3 -m pip install --quiet $(PYTHON_PACKAGES) \
	  || python3 -m pip install --quiet --break-system-packages $(PYTHON_PACKAGES) \
	  || { echo "cannot install the Python packages (python3 -m pip install $(PYTHON_PACKAGES))"; exit 1; }

# Installs missing Debian packages (as root, or through sudo) and checks cargo.
deps:
	@command -v $(CARGO) >/dev/null || { echo "cargo not found: install Rust 1.95 with rustup (https://rustup.rs)"; exit 1; }
	@command -v clippy-driver >/dev/null && command -v rustfmt >/dev/null || { echo "clippy or rustfmt not found: rustup component add clippy rustfmt"; exit 1; }
	@missing=""; for p in $(APT_PACKAGES); do dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q "ok installed" || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  if ! command -v apt-get >/dev/null; then echo "missing system packages:$$missing (install them with your package manager)"; exit 1; fi; \
	  if [ "$$(id -u)" = 0 ]; then SUDO=""; elif command -v sudo >/dev/null; then SUDO="sudo"; else echo "missing packages:$$missing; run as root or install sudo"; exit 1; fi; \
	  echo "installing:$$missing"; \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq --no-install-recommends $$missing; \
	fi
