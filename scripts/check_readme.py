"""Run every command of the README's command blocks as written, in order, in a fresh clone of
this checkout: the install lines first, then each ``discodance ...`` line with a time limit.

A command passes when it exits 0, or, for a training still running at its limit, when Ctrl-C
(SIGINT) then stops it at a checkpoint (exit 130 and the message naming it), so that the lines
after it (resume, eval, plot, finetune) find a run to work on.

    python scripts/check_readme.py [--limit 90] [--keep DIR]
"""
import argparse
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def commands(readme: str) -> list[str]:
    """The README's shell lines, comments and continuation-free, in order."""
    lines = []
    for block in re.findall(r"```bash\n(.*?)```", readme, re.S):
        for line in block.splitlines():
            line = line.split(" # ")[0].strip() if not line.lstrip().startswith("#") else ""
            if line:
                lines.append(line)
    return lines


def run(line: str, cwd: Path, limit: float, env: dict) -> tuple[bool, str]:
    started = time.time()
    proc = subprocess.Popen(["bash", "-c", line], cwd=cwd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True, start_new_session=True)
    try:
        out, _ = proc.communicate(timeout=limit)
        return proc.returncode == 0, out
    except subprocess.TimeoutExpired:
        proc.send_signal(signal.SIGINT)
        try:
            out, _ = proc.communicate(timeout=600)
        except subprocess.TimeoutExpired:
            proc.kill()
            return False, f"still running {time.time() - started:.0f} s after Ctrl-C"
        stopped = proc.returncode == 130 and "last checkpoint" in out  # (a training: "the ...", a sweep: "each at its ...")
        return stopped, out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--limit", type=float, default=90, help="seconds a command may run before Ctrl-C")
    parser.add_argument("--keep", type=Path, help="clone here and keep it (default: a temporary folder)")
    args = parser.parse_args()
    where = args.keep or Path(tempfile.mkdtemp(prefix="discodance-readme-"))
    clone = where / "discodance"
    subprocess.run(["git", "clone", "-q", str(ROOT), str(clone)], check=True)
    lines = commands((clone / "README.md").read_text())
    installs = [line for line in lines if "pip install" in line]
    rest = [line for line in lines if "pip install" not in line]
    failed = 0
    for line in installs[:1]:  # the quick start: a venv, the core install, a short training
        ok, out = run(line, clone, 3600, {"PATH": "/usr/bin:/bin", "HOME": str(where)})
        print(("ok    " if ok else "FAIL  ") + line, flush=True)
        failed += not ok
    venv = clone / ".venv" / "bin"
    ok, out = run(f"{venv}/pip install -q -e '.[all]'", clone, 3600, {"PATH": "/usr/bin:/bin", "HOME": str(where)})
    env = {"PATH": f"{venv}:/usr/bin:/bin", "HOME": str(where)}
    for line in rest:
        ok, out = run(line, clone, args.limit, env)
        print(("ok    " if ok else "FAIL  ") + line, flush=True)
        if not ok:
            failed += 1
            print("      " + "\n      ".join(out.strip().splitlines()[-5:]))
    if args.keep is None:
        shutil.rmtree(where, ignore_errors=True)
    print(f"{len(installs[:1]) + len(rest) - failed} of {len(installs[:1]) + len(rest)} commands ran as written")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
