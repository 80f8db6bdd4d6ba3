# Set-up and the top-level jobs. A fresh machine needs only a Rust toolchain,
# a C compiler and Python with pip: everything else is provisioned here, under target/tools.
#
#   make reproduce   the main job
#   make test        the whole test suite (portable build, OSQP included),
#                    the sweep's tests on a real single-node Slurm last
#   make test-slurm  those alone: start a single-node Slurm, run them, stop it
#   make slurm-start / slurm-stop   that cluster alone (root or sudo)
#   make bench       the criterion benches in the native build (BENCH=name for one)
#   make bench-table the book's benchmark table from the results of make bench

SHELL := /bin/bash
space := $(subst ,, )
TOOLS := $(CURDIR)/target/tools
VENV := $(TOOLS)/venv
# The cmake crate (used by osqp-sys) runs the program named by $CMAKE.
export CMAKE := $(VENV)/bin/cmake
MDBOOK := $(TOOLS)/bin/mdbook
# MuJoCo and numpy for the co-simulation client (experiments/cosim), pinned;
# the stamp records that this exact set is installed, so pip runs once.
PY_PINS := mujoco==4.1.0 numpy==2.4.6
PY_STAMP := $(VENV)/.cosim-$(subst ==,-,$(subst $(space),_,$(PY_PINS)))

# The native build: tuned for this CPU, with fused multiply-adds. Its own
# target directory, so that switching between it and the portable default
# does not rebuild everything.
NATIVE_FLAGS := -C target-cpu=native -C llvm-args=-unroll-threshold=1000
NATIVE := RUSTFLAGS="$(NATIVE_FLAGS)" CARGO_TARGET_DIR=$(CURDIR)/target/native
BENCH ?=

.PHONY: reproduce test bench native tools book clean-tools

tools: $(CMAKE) $(PY_STAMP)

$(CMAKE):
	python3 -m venv $(VENV)
	$(VENV)/bin/python -m pip install --quiet cmake

$(PY_STAMP): | $(CMAKE)
	$(VENV)/bin/python -m pip install --quiet $(PY_PINS)
	touch $@

$(MDBOOK):
	cargo install mdbook --locked --root $(TOOLS)

# The main job: what the loader understood of the bundled model, its
# dynamics at the home state, every inner-loop solver on the QP sequence
# recorded from a closed loop of the controller, the shipped scenarios
# through the simulator (into out/simulate/), then every study (Table I,
# scenario1, weightings, envelope, stiffness_laws, solvers, mismatch; the
# settings in experiments/<study>.toml) into out/<study>/ and the report
# out/REPORT.md. REPRODUCE_FLAGS=--quick for the shortened campaign.
REPRODUCE_FLAGS ?=
HOME_STATE := {"p_b":[0,0,1.5],"quat_b":[1,0,0,0],"q_a":[0,-0.7853981633974483,-0.7853981633974483],"v_b":[0,0,0],"omega_b":[0,0,0],"dq_a":[0,0,0]}

reproduce: tools
	cargo build --release --features osqp
	target/release/aphri inspect models/hexarotor_arm.toml --describe
	echo '$(HOME_STATE)' | target/release/aphri inspect models/hexarotor_arm.toml
	for solver in active-set clarabel osqp psfl; do \
		target/release/aphri qp replay benches/data/qp_pf.jsonl --solver $$solver || exit 1; \
	done
	for scenario in hover pulses guided; do \
		target/release/aphri simulate experiments/scenarios/$$scenario.toml --out out/simulate/$$scenario --force || exit 1; \
	done
	cargo run --release --features osqp -p aphri-experiments --bin reproduce -- $(REPRODUCE_FLAGS)

test: tools
	cargo test --workspace --features osqp
	$(MAKE) test-slurm

# A real single-node Slurm on this machine (experiments/slurm/cluster:
# apt-get install slurmctld slurmd munge if missing, the node's name and CPU
# count detected at start, the daemons without systemd; state in
# target/slurm). test-slurm runs the test that make test ignores:
# sweep.sbatch through sbatch (array, then the merge held with afterok)
# against an unsharded run. It stops the cluster whatever the outcome, and
# fails when the cluster cannot be started.
SLURM_STATE := $(CURDIR)/target/slurm
SLURM_CLUSTER := SLURM_STATE=$(SLURM_STATE) experiments/slurm/cluster
.PHONY: slurm-start slurm-stop test-slurm

slurm-start:
	$(SLURM_CLUSTER) start

slurm-stop:
	$(SLURM_CLUSTER) stop

# The same cargo selection as make test (so nothing is rebuilt: a single
# --test would unify other features), its ignored tests filtered by name.
test-slurm: $(CMAKE) slurm-start
	SLURM_CONF=$(SLURM_STATE)/slurm.conf cargo test --workspace --features osqp -- --ignored real_slurm_; \
		rc=$$?; $(SLURM_CLUSTER) stop; exit $$rc

bench: tools
	$(NATIVE) cargo bench --features osqp,fma $(if $(BENCH),--bench $(BENCH),)

# The release binary of the native build, for timing runs (target/native/release/aphri).
native: tools
	$(NATIVE) cargo build --release --features osqp,fma

book: $(MDBOOK)
	$(MDBOOK) build book

clean-tools:
	rm -rf $(TOOLS)

# The book's benchmark table (book/src/bench-table.md) from the native
# build's criterion results: run `make bench` first.
.PHONY: bench-table
bench-table:
	BENCH_FLAGS='RUSTFLAGS="$(NATIVE_FLAGS)", --features osqp,fma' python3 book/bench_table.py
