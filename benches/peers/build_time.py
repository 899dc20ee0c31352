"""Build time of a downstream crate per robot of the peer benchmark (not part of CI):

    python3 benches/peers/build_time.py --repo . --robots-dir DIR [--robots a,b] [--work DIR] [--no-release]
                                        [--optimised-macro]

DIR is example-robot-data's `robots` folder (`pip install example-robot-data==6.0.0`: it is
`<site-packages>/cmeel.prefix/share/example-robot-data/robots`). For each robot a crate holding
one `gait_model!` of it (every function), gaitgen already built, is touched and timed:
`cargo check` (the first after the model changed) and `cargo build --release` wall clock, and
rustc's own split of a check without incremental reuse (`-Z time-passes`, through
RUSTC_BOOTSTRAP: macro expansion, type checking, borrow checking).
`--optimised-macro` builds the crate's proc macros optimised, as the README recommends
(`[profile.*.build-override] opt-level = 3`; by default Cargo builds them unoptimised, in both
profiles). Writes `<work>/build_time.json` and prints a table.
"""

import argparse
import json
import os
import re
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from peers import ROBOTS  # noqa: E402

PASSES = ["macro_expand_crate", "type_check_crate", "MIR_borrow_checking", "total"]


# What the README recommends a downstream crate add for an optimised `gait_model!`.
OPTIMISED_MACRO = """
[profile.dev.build-override]
opt-level = 3

[profile.release.build-override]
opt-level = 3
"""


def crate(work, repo, source, optimised_macro=False):
    os.makedirs(os.path.join(work, "src"), exist_ok=True)
    with open(os.path.join(work, "Cargo.toml"), "w") as f:
        f.write(f"""[package]
name = "gaitgen_build_time"
version = "0.0.0"
edition = "2021"
publish = false

[dependencies]
gaitgen = {{ path = "{repo}" }}

[workspace]
""" + (OPTIMISED_MACRO if optimised_macro else ""))
    with open(os.path.join(work, "src", "lib.rs"), "w") as f:
        f.write(source)


def timed(cmd, cwd, env=None):
    os.utime(os.path.join(cwd, "src", "lib.rs"))
    t0 = time.perf_counter()
    out = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True)
    seconds = time.perf_counter() - t0
    if out.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed:\n{out.stderr[-3000:]}")
    return seconds, out.stderr


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repo", required=True)
    ap.add_argument("--robots-dir", required=True)
    ap.add_argument("--robots", default="")
    ap.add_argument("--work", default="target/peers/build_time")
    ap.add_argument("--no-release", action="store_true", help="time the checks only")
    ap.add_argument("--optimised-macro", action="store_true", help="build the proc macros optimised")
    args = ap.parse_args()
    repo, work = os.path.abspath(args.repo), os.path.abspath(args.work)
    wanted = set(filter(None, args.robots.split(",")))
    # gaitgen built first, in both profiles, on a crate without a model. Every check runs with
    # RUSTC_BOOTSTRAP set (cargo rebuilds every dependency when it changes).
    env = dict(os.environ, RUSTC_BOOTSTRAP="1")
    opt = args.optimised_macro
    crate(work, repo, "pub use gaitgen;\n", opt)
    subprocess.run(["cargo", "check"], cwd=work, env=env, check=True, capture_output=True)
    subprocess.run(["cargo", "build", "--release"], cwd=work, check=True, capture_output=True)
    rows = []
    for name, rel in ROBOTS:
        if wanted and name not in wanted:
            continue
        path = os.path.join(repo, rel[5:]) if rel.startswith("repo:") else os.path.join(args.robots_dir, rel)
        crate(work, repo, f'gaitgen::gait_model!("{path}", name = Robot);\n', opt)
        check, _ = timed(["cargo", "check"], work, env)
        # The split of a check without incremental reuse (a first build's).
        fresh = dict(env, CARGO_INCREMENTAL="0")
        _, passes = timed(["cargo", "rustc", "--profile", "check", "--", "-Z", "time-passes"], work, fresh)
        split = {}
        for p in PASSES:
            m = re.findall(rf"time:\s+([0-9.]+);[^\n]*\t{p}\n", passes)
            split[p] = float(m[-1]) if m else None
        release = None if args.no_release else timed(["cargo", "build", "--release"], work)[0]
        rows.append(dict(robot=name, check_s=check, release_s=release, **split))
        print(f"{name:12} check {check:6.1f} s (expansion {split['macro_expand_crate']:.1f}, type check "
              f"{split['type_check_crate']:.1f}, borrow check {split['MIR_borrow_checking']:.1f} of "
              f"{split['total']:.1f} s with time-passes)  release "
              + ("-" if release is None else f"{release:.1f} s"), flush=True)
    json.dump(rows, open(os.path.join(work, "build_time.json"), "w"), indent=1)


if __name__ == "__main__":
    main()
