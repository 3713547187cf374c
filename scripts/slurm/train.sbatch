#!/bin/bash
# Multi-node DDP training of the paper's KITTI recipe on SLURM, requeued on preemption or time limit.
#
#   sbatch scripts/slurm/train.sbatch                   # from the project root
#   RUN_NAME=kitti-a sbatch scripts/slurm/train.sbatch  # another run
#
# One task per GPU: --ntasks-per-node must equal --gpus-per-node, and the dvo command passes them to
# Lightning as --trainer.devices / --trainer.num_nodes. Lightning detects SLURM (SLURMEnvironment) and
# takes ranks, the main address and port from the SLURM variables.
#
# Requeue: 90 s before the time limit SLURM sends SIGUSR1 to the tasks (--signal); Lightning's SLURM
# plugin then saves runs/<name>/hpc_ckpt_<n>.ckpt and calls `scontrol requeue $SLURM_JOB_ID`. A preempted
# job is requeued by SLURM itself (--requeue, on partitions with PreemptMode=REQUEUE). Either way the
# requeue sends SIGTERM to the tasks: `dvo fit` saves runs/<name>/checkpoints/last.ckpt at the end of the
# running step and exits (status 143). The relaunched job runs this same command: the run name is fixed
# (--name), so `dvo fit` finds last.ckpt and resumes from it (same step, same wandb run, exact mid-epoch
# position; the final weights equal an uninterrupted run's, tests/test_cluster.py). Lightning's hpc
# checkpoint, written inside its signal handler mid-step, is only the fallback of a run without last.ckpt.
#
# Another preset or more options: CONFIG=conf/tum_paper.yaml sbatch scripts/slurm/train.sbatch --trainer.max_steps 1000
# (the options after the script go to `dvo fit`; sbatch options before it replace the directives below).
#
#SBATCH --job-name=dvo-kitti
#SBATCH --nodes=2
#SBATCH --ntasks-per-node=4
#SBATCH --gpus-per-node=4
#SBATCH --cpus-per-task=8
#SBATCH --mem=0
#SBATCH --time=24:00:00
#SBATCH --requeue
#SBATCH --signal=SIGUSR1@90
#SBATCH --open-mode=append
#SBATCH --output=dvo-kitti-%j.out

set -euo pipefail

RUN_NAME=${RUN_NAME:-kitti_paper-ddp}
export WANDB_MODE=${WANDB_MODE:-offline}  # compute nodes rarely reach the internet: `wandb sync` later

CONFIG=${CONFIG:-conf/kitti_paper.yaml}

srun .venv/bin/dvo fit --config "$CONFIG" --name "$RUN_NAME" \
    --trainer.strategy ddp --trainer.devices "$SLURM_NTASKS_PER_NODE" --trainer.num_nodes "$SLURM_NNODES" \
    --save_every_n_steps 500 "$@"
