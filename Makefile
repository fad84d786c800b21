# cranetwin: the two set-up commands of the README, and their helpers.
# Each target installs what it needs that is missing, then calls cargo.

SHELL := /bin/bash
CARGO ?= cargo
# Debian packages the build, tests and demo need (checked with dpkg-query).
# mesa-vulkan-drivers: lavapipe, the software Vulkan adapter for rendering without a GPU;
# ffmpeg: the clip's MP4.
APT_PACKAGES ?= pkg-config libudev-dev mesa-vulkan-drivers libvulkan1 ffmpeg python3 python3-pip xvfb xauth
OUT ?= out

.PHONY: demo test lint bench deps python-deps

# The main job: run the default scene and write its outputs to $(OUT)/.
demo: deps
	$(CARGO) build --release --locked
	mkdir -p $(OUT)
	./target/release/cranetwin run scenes/default.toml --signals $(OUT)/default.csv --plots $(OUT)/plots \
	  --frames $(OUT)/frames --video $(OUT)/default.mp4
	@echo "demo outputs are in $(OUT)/: video $(OUT)/default.mp4, frames $(OUT)/frames/, signals $(OUT)/default.csv, plots $(OUT)/plots/"

# The whole test suite, lints included.
# The FMU's library (the fmu tests load it) is built in the same invocation as the test
# targets, so both see one feature set (the dev-dependencies' features unified in) and
# `cargo test` after it compiles nothing again.
test: deps python-deps lint
	$(CARGO) build --locked --workspace --lib --bins --tests --examples
	$(CARGO) test --locked

lint: deps
	$(CARGO) fmt --check
	$(CARGO) clippy --locked --all-targets -- -D warnings

bench: deps
	$(CARGO) bench --locked

# The Python packages of the tests: the client example's iceoryx2 (same version as the
# crate), fmpy and OSP's libcosimpy, the independent FMI importers the FMU is validated with.
PYTHON_PACKAGES ?= iceoryx2==0.10.0 fmpy==0.3.32 libcosimpy==0.0.6
python-deps:
	@python3 -c "import iceoryx2, fmpy, libcosimpy" 2>/dev/null || python3 -m pip install --quiet $(PYTHON_PACKAGES) \
	  || python3 -m pip install --quiet --break-system-packages $(PYTHON_PACKAGES) \
	  || { echo "cannot install the Python packages (python3 -m pip install $(PYTHON_PACKAGES))"; exit 1; }

# Installs missing Debian packages (as root, or through sudo) and checks cargo.
deps:
	@command -v $(CARGO) >/dev/null || { echo "cargo not found: install Rust 1.95 with rustup (https://rustup.rs)"; exit 1; }
	@missing=""; for p in $(APT_PACKAGES); do dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q "ok installed" || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  if ! command -v apt-get >/dev/null; then echo "missing system packages:$$missing (install them with your package manager)"; exit 1; fi; \
	  if [ "$$(id -u)" = 0 ]; then SUDO=""; elif command -v sudo >/dev/null; then SUDO="sudo"; else echo "missing packages:$$missing; run as root or install sudo"; exit 1; fi; \
	  echo "installing:$$missing"; \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq --no-install-recommends $$missing; \
	fi
