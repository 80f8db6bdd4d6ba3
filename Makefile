# Set-up and the top-level jobs. A fresh machine needs only a Rust toolchain,
# a C compiler and Python with pip: everything else is provisioned here, under target/tools.
#
#   make reproduce   the main job
#   make test        the whole test suite (all features, OSQP included)

SHELL := /bin/bash
TOOLS := $(CURDIR)/target/tools
VENV := $(TOOLS)/venv
# The cmake crate (used by osqp-sys) runs the program named by $CMAKE.
export CMAKE := $(VENV)/bin/cmake
MDBOOK := $(TOOLS)/bin/mdbook

.PHONY: reproduce test tools book clean-tools

tools: $(CMAKE)

$(CMAKE):
	python3 -m venv $(VENV)
	$(VENV)/bin/pip install --quiet cmake

$(MDBOOK):
	cargo install mdbook --locked --root $(TOOLS)

reproduce: tools
	cargo run --release --features osqp -- inspect models/hexarotor_arm.toml --describe

test: tools
	cargo test --workspace --all-features

book: $(MDBOOK)
	$(MDBOOK) build book

clean-tools:
	rm -rf $(TOOLS)
