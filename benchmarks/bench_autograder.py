"""The Gradescope autograder's image: what setup.sh downloads and installs, how long it takes, and each run.

Builds the zip, then plays Gradescope: setup.sh in a stand-in /autograder (``CGFS_AUTOGRADER_ROOT``)
with the given ``python3`` first on PATH, then run_autograder, one fresh process per submission, on a
right answer and on one with a mistake. Also times a run whose kernel cache is missing (what a
container on another processor model than the image's builder pays: the kernel is keyed by CPU).

    .venv/bin/python benchmarks/bench_autograder.py [--python3 PATH] [--runs 3]

The download size is the size of the wheels pip fetches for requirements.txt (``pip download``, no
cache), which is what a fresh image downloads; the installed size is the virtual environment's.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SYSTEM_PATH = "/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin"


def size_of(path: Path) -> int:
    return sum(p.lstat().st_size for p in path.rglob("*") if p.is_file() and not p.is_symlink())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--python3", help="the image's python3 (default: the system's)")
    parser.add_argument("--runs", type=int, default=3)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="cgfs-bench-autograder-") as work:
        work = Path(work)
        zip_path = work / "autograder.zip"
        subprocess.run([sys.executable, "-m", "cgfs", "autograder", "build", str(zip_path), "--exercise", "4.3"],
                       check=True, capture_output=True)  # fmt: skip
        root = work / "autograder"
        (root / "source").mkdir(parents=True)
        subprocess.run(["unzip", "-q", str(zip_path), "-d", str(root / "source")], check=True)
        fake = work / "bin"
        fake.mkdir()
        if args.python3:
            (fake / "python3").symlink_to(args.python3)
        env = {k: v for k, v in os.environ.items() if not k.startswith(("PYTHON", "VIRTUAL_ENV"))}
        env.update(PATH=f"{fake}:{SYSTEM_PATH}", CGFS_AUTOGRADER_ROOT=str(root))

        wheels = work / "wheels"
        requirements = root / "source" / "requirements.txt"
        subprocess.run(["/usr/bin/python3", "-m", "pip", "download", "-q", "--no-cache-dir", "--only-binary", ":all:",
                        "-r", str(requirements), "-d", str(wheels)], check=True, env=env)  # fmt: skip
        download = sum(p.stat().st_size for p in wheels.iterdir()) + next(root.glob("source/cgfs-*.whl")).stat().st_size
        start = time.perf_counter()
        setup = subprocess.run(["bash", str(root / "source" / "setup.sh")], capture_output=True, text=True, env=env)
        setup_s = time.perf_counter() - start
        if setup.returncode != 0:
            sys.exit(f"setup.sh failed:\n{setup.stdout}\n{setup.stderr}")
        print(setup.stdout.strip())
        print(f"setup.sh: {setup_s:.0f} s; download {download / 1e6:.0f} MB "
              f"({', '.join(sorted(p.name.split('-')[0] for p in wheels.iterdir()))}, cgfs); "
              f"installed {size_of(root / 'cgfs-venv') / 1e6:.0f} MB in cgfs-venv, "
              f"{size_of(root / 'cgfs-cache') / 1e6:.1f} MB kernel cache")  # fmt: skip

        right = (ROOT / "tests" / "submissions" / "chapter4" / "partial_lighting_only.py").read_text()
        sys.path.insert(0, str(ROOT))
        from cgfs.teaching.material.chapter import load_chapter

        mistake = load_chapter().mistake("cl-shadow-t-min-zero").submission_text()

        def run(source: str) -> float:
            for folder in ("submission", "results"):
                shutil.rmtree(root / folder, ignore_errors=True)
                (root / folder).mkdir()
            (root / "submission" / "chapter4.py").write_text(source)
            start = time.perf_counter()
            subprocess.run(["bash", str(root / "source" / "run_autograder")], check=True, env=env,
                           capture_output=True)  # fmt: skip
            return time.perf_counter() - start

        times = [run(right if k % 2 == 0 else mistake) for k in range(args.runs * 2)]
        print(f"run_autograder per submission (exercise 4.3, kernel built at setup): "
              f"{min(times):.1f} to {max(times):.1f} s over {len(times)} runs")  # fmt: skip
        kept = root / "cgfs-cache.kept"
        (root / "cgfs-cache").rename(kept)
        (root / "cgfs-cache").mkdir(mode=0o700)
        cold = run(right)
        shutil.rmtree(root / "cgfs-cache")
        kept.rename(root / "cgfs-cache")
        print(f"run_autograder without the kernel cache (another processor model): {cold:.1f} s; "
              f"load {os.getloadavg()[0]:.1f}")  # fmt: skip


if __name__ == "__main__":
    main()
