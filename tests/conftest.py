"""Shared fixtures."""

import contextlib
import errno
import json
import os
import pwd
import shutil
import signal
import socket
import subprocess
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

import pytest


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """The real dataset samples in ../shared/data (relative to the project root); skips when absent."""
    root = (Path(__file__).parents[1] / ".." / "shared" / "data").resolve()
    if not root.is_dir():
        pytest.skip(f"real sample data not found at {root} (expected ../shared/data beside the project)")
    return root


os.environ.setdefault("WANDB_MODE", "disabled")

DEMO_CONFIG = Path(__file__).parents[1] / "conf" / "demo.yaml"


@pytest.fixture(scope="session")
def tiny_synthetic(tmp_path_factory: pytest.TempPathFactory) -> dict[str, str]:
    """A tiny synthetic KITTI-layout dataset (3 sequences x 160 frames at 32x96), rendered once per session.

    Returns the data options of `conf/demo.yaml` that point a run at it.
    """
    from dvo.data.datamodules import SyntheticDataModule

    root = tmp_path_factory.mktemp("synthetic")
    options = {"root": str(root), "sequences": 3, "frames": 160, "image_size": [32, 96], "val_count": 1}
    SyntheticDataModule(**options, cache_dir=str(root / "cache")).generate()
    return {**{k: str(v) for k, v in options.items()}, "cache_dir": str(root / "cache")}


@pytest.fixture(scope="session")
def tiny_run(tiny_synthetic: dict[str, str], tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A run directory of a 3-step demo fit on the tiny synthetic data (width 1/16, windows of 5)."""
    runs = tmp_path_factory.mktemp("runs")
    args = ["fit", "--config", str(DEMO_CONFIG), "--name", "tiny", "--runs_dir", str(runs), "--wandb", "false",
            "--data.init_args.seq_len", "5", "--model.init_args.network.init_args.width", "0.0625",
            "--trainer.max_steps", "3", "--trainer.val_check_interval", "3", "--trainer.enable_progress_bar", "false",
            "--trainer.enable_model_summary", "false"]
    for key, value in tiny_synthetic.items():
        args += [f"--data.init_args.{key}", value.replace("'", "")]
    from dvo.cli import main

    assert main(args) == 0
    return runs / "tiny"


def fit_args(data: dict[str, str], runs_dir: Path) -> list[str]:
    """`dvo fit` options of a run that takes seconds: the demo preset on the data options `data` (those of
    `tiny_synthetic`), width 1/16, 6 steps, run directories in `runs_dir`."""
    args = ["--config", str(DEMO_CONFIG), "--runs_dir", str(runs_dir), "--wandb", "false"]
    for key, value in data.items():
        args += [f"--data.init_args.{key}", value.replace("'", "")]
    return [
        *args,
        "--data.init_args.seq_len", "5",
        "--model.init_args.network.init_args.width", "0.0625",
        "--trainer.max_steps", "6",
        "--trainer.val_check_interval", "3",
        "--trainer.log_every_n_steps", "1",
        "--trainer.enable_progress_bar", "false",
        "--trainer.enable_model_summary", "false",
    ]


@pytest.fixture
def tiny_fit_args(tiny_synthetic: dict[str, str], tmp_path: Path) -> list[str]:
    """`dvo fit` options of a run that takes seconds (`fit_args`), run directories under `tmp_path/runs`."""
    return fit_args(tiny_synthetic, tmp_path / "runs")


# The body of a 2x2 sweep file of tiny runs (seq_len 4, 5 x tracking, full), without test, for `tiny_run_file`.
GRID_2X2 = """name: grid
grid:
  data.init_args.seq_len: [4, 5]
  model.init_args.network.init_args.mode: [tracking, full]
labels:
  data.init_args.seq_len: T
  model.init_args.network.init_args.mode: ""
test: false
"""


def tiny_run_file(path: Path, args: list[str], body: str) -> Path:
    """A sweep or search file whose cells run `fit_args` options `args` (minus those the file sets itself)."""
    configs = args[args.index("--config") + 1]
    rest = [a for i, a in enumerate(args) if i not in (args.index("--config"), args.index("--config") + 1)]
    runs_at = rest.index("--runs_dir")
    del rest[runs_at : runs_at + 2]
    path.write_text(f"configs: [{configs}]\nargs: {json.dumps(rest)}\n{body}")
    return path


def _server_user() -> str | None:
    """The user to run a database server as: None (this one) unless root, then `postgres`; skips if absent."""
    if os.geteuid() != 0:
        return None
    try:
        return pwd.getpwnam("postgres").pw_name
    except KeyError:
        pytest.skip("PostgreSQL refuses to run as root and there is no `postgres` user (apt-get install postgresql)")


@pytest.fixture(scope="session")
def postgres_url() -> Iterator[str]:
    """A throwaway PostgreSQL server (Debian's `postgresql` package) listening on a Unix socket in a temp dir,
    as the SQLAlchemy URL of its `postgres` database; skips when the binaries are absent or it cannot start."""
    found = sorted(Path("/usr/lib/postgresql").glob("*/bin/pg_ctl"))
    if not found:
        pytest.skip("PostgreSQL server not installed: no /usr/lib/postgresql/*/bin/pg_ctl (apt-get install postgresql)")
    bin_dir, user = found[-1].parent, _server_user()
    root = Path(tempfile.mkdtemp(prefix="dvo-pg-"))  # short: a socket path has at most 107 characters
    if user:
        shutil.chown(root, user)

    def pg(*args: str) -> subprocess.CompletedProcess:
        return subprocess.run([str(bin_dir / args[0]), *args[1:]], user=user, capture_output=True, text=True,
                              timeout=120)

    data = str(root / "data")
    steps = [("initdb", "-D", data, "-U", "postgres", "--auth=trust", "--no-sync", "-E", "UTF8"),
             ("pg_ctl", "-D", data, "-l", str(root / "server.log"), "-w", "start",
              "-o", f"-k {root} -c listen_addresses='' -c fsync=off")]
    for step in steps:
        done = pg(*step)
        if done.returncode != 0:
            shutil.rmtree(root, ignore_errors=True)
            pytest.skip(f"PostgreSQL test server did not start: {step[0]}: {(done.stderr or done.stdout).strip()}")
    try:
        yield f"postgresql://postgres@/postgres?host={root}"
    finally:
        pg("pg_ctl", "-D", data, "-m", "immediate", "stop")
        shutil.rmtree(root, ignore_errors=True)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


SLURM_CONF = """ClusterName=dvotest
SlurmctldHost={host}(127.0.0.1)
SlurmctldPort={ctld_port}
SlurmdPort={d_port}
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket={root}/munge.socket
StateSaveLocation={root}/state
SlurmdSpoolDir={root}/spool
SlurmctldPidFile={root}/slurmctld.pid
SlurmdPidFile={root}/slurmd.pid
SlurmctldLogFile={root}/slurmctld.log
SlurmdLogFile={root}/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
MpiDefault=none
ReturnToService=2
InactiveLimit=0
KillWait=30
NodeName={host} NodeAddr=127.0.0.1 CPUs={cpus} RealMemory=1000 State=UNKNOWN
PartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP
"""


@pytest.fixture(scope="session")
def slurm_cluster() -> Iterator[Path]:
    """A single-node SLURM cluster (Debian's `slurm-wlm` and `munge`: munged, slurmctld and slurmd on
    localhost, CPU only, one CPU a task) in a temp dir; `SLURM_CONF` points the client commands at it for the
    session. Yields the folder of its logs. Skips when the binaries are absent, without root, or when the
    node does not come up."""
    binaries = [shutil.which(b) or f"/usr/sbin/{b}" for b in ("munged", "mungekey", "slurmctld", "slurmd")]
    missing = [b for b in binaries if not Path(b).is_file()] + [b for b in ("sbatch", "sinfo") if not shutil.which(b)]
    if missing:
        pytest.skip(f"SLURM test cluster: {missing} not installed (apt-get install slurm-wlm munge)")
    if os.geteuid() != 0:
        pytest.skip("SLURM test cluster: slurmd must run as root")
    munged, mungekey, slurmctld, slurmd = binaries
    root = Path(tempfile.mkdtemp(prefix="dvo-slurm-"))  # short: the munge socket path has at most 107 characters
    for sub in ("state", "spool"):
        (root / sub).mkdir()
    conf = root / "slurm.conf"
    conf.write_text(SLURM_CONF.format(host=socket.gethostname().split(".")[0], root=root, cpus=os.cpu_count() or 1,
                                      ctld_port=_free_port(), d_port=_free_port()))
    os.environ["SLURM_CONF"] = str(conf)
    steps = [[mungekey, "--create", f"--keyfile={root}/munge.key"],
             [munged, "--force", f"--socket={root}/munge.socket", f"--key-file={root}/munge.key",
              f"--pid-file={root}/munged.pid", f"--log-file={root}/munged.log", f"--seed-file={root}/munge.seed"],
             [slurmctld, "-c"], [slurmd]]

    def stop() -> None:
        subprocess.run(["scancel", "--full", "--quiet", "--user", "root"], capture_output=True, timeout=30)
        for pid_file in ("slurmd.pid", "slurmctld.pid", "munged.pid"):
            with contextlib.suppress(OSError, ValueError):
                os.kill(int((root / pid_file).read_text()), signal.SIGTERM)
        del os.environ["SLURM_CONF"]

    for step in steps:
        done = subprocess.run(step, capture_output=True, text=True, timeout=60)
        if done.returncode != 0:
            stop()
            why = (done.stderr or done.stdout).strip()
            pytest.skip(f"SLURM test cluster did not start: {Path(step[0]).name}: {why}")
    deadline = time.monotonic() + 60
    while subprocess.run(["sinfo", "-h", "-o", "%t"], capture_output=True, text=True).stdout.strip() != "idle":
        if time.monotonic() > deadline:
            stop()
            pytest.skip(f"SLURM test cluster: the node did not become idle in 60 s (logs in {root})")
        time.sleep(0.5)
    try:
        yield root
    finally:
        stop()
        shutil.rmtree(root, ignore_errors=True)


@contextlib.contextmanager
def _tmpfs(folder: Path, options: str) -> Iterator[Path]:
    """A tmpfs mounted at `folder` with mount `options`; skips where the test may not mount one."""
    folder.mkdir(parents=True, exist_ok=True)
    if subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(folder)], capture_output=True).returncode:
        pytest.skip("cannot mount a tmpfs here (not root, or no mount permission)")
    try:
        yield folder
    finally:
        subprocess.run(["umount", "-l", str(folder)], check=True)


@pytest.fixture
def full_disk(tmp_path: Path) -> Iterator[Path]:
    """A real tmpfs with no byte free."""
    with _tmpfs(tmp_path / "full", "size=64k") as folder:
        with (folder / "filler").open("wb", buffering=0) as f:
            try:
                while True:
                    f.write(b"\0" * 4096)
            except OSError as err:
                assert err.errno == errno.ENOSPC
        yield folder


@pytest.fixture
def small_disk(tmp_path: Path) -> Iterator[Path]:
    """A real empty 1 MiB tmpfs: room for a tiny run's logs and plots, not for its checkpoint."""
    with _tmpfs(tmp_path / "small", "size=1m") as folder:
        yield folder


@pytest.fixture
def read_only(tmp_path: Path) -> Iterator[Path]:
    """A real read-only tmpfs (as root, `chmod 555` refuses nothing)."""
    with _tmpfs(tmp_path / "ro", "ro,size=64k") as folder:
        yield folder
