"""The scaling model's tools (scripts/bench-model): the MPI call counter against a program whose calls are known,
and the model's decomposition and communication costs against figures worked by hand."""
import math
import subprocess
import sys

import pytest

from conftest import TOP, mpirun

sys.path.insert(0, str(TOP / "tools"))
import scaling_model  # noqa: E402

PROGRAM = r"""
#include <mpi.h>
int main(int argc, char **argv)
{
    MPI_Init(&argc, &argv);
    int rank, n;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &n);
    double out[10] = {0}, in[10], x = 1, y;
    int counts[2] = {3, 5}, displs[2] = {0, 3}, rcounts[2];
    double all[8] = {0}, got[16];
    MPI_Request r[3];
    for (int i = 0; i < 3; i++) MPI_Isend(out, 10, MPI_DOUBLE, (rank + 1) % n, i, MPI_COMM_WORLD, &r[i]);
    for (int i = 0; i < 3; i++) MPI_Recv(in, 10, MPI_DOUBLE, (rank + n - 1) % n, i, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    MPI_Waitall(3, r, MPI_STATUSES_IGNORE);
    MPI_Send(out, 4, MPI_INT, (rank + 1) % n, 9, MPI_COMM_WORLD);
    MPI_Recv(in, 4, MPI_INT, (rank + n - 1) % n, 9, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    for (int i = 0; i < 2; i++) MPI_Allreduce(&x, &y, 1, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
    MPI_Alltoall(out, 2, MPI_DOUBLE, in, 2, MPI_DOUBLE, MPI_COMM_WORLD);
    MPI_Alltoall(counts, 1, MPI_INT, rcounts, 1, MPI_INT, MPI_COMM_WORLD);
    int mine = counts[rank], from[2] = {mine, mine}, at[2] = {0, mine};   /* each rank gets counts[rank] from each */
    MPI_Alltoallv(all, counts, displs, MPI_DOUBLE, got, from, at, MPI_DOUBLE, MPI_COMM_WORLD);
    MPI_Allgather(MPI_IN_PLACE, 0, MPI_DATATYPE_NULL, got, 2, MPI_DOUBLE, MPI_COMM_WORLD);
    MPI_Barrier(MPI_COMM_WORLD);
    MPI_Finalize();
    return 0;
}
"""


def test_the_counter_counts_each_call_and_its_bytes(tmp_path):
    (tmp_path / "p.c").write_text(PROGRAM)
    subprocess.run(["mpicc", "p.c", "-o", "p"], cwd=tmp_path, check=True)
    lib = TOP / "build" / "lib" / "libsedi_mpi_counts.so"
    subprocess.run([*mpirun(2), "-x", f"LD_PRELOAD={lib}", "-x", f"SEDI_MPI_COUNTS={tmp_path}", "./p"],
                   cwd=tmp_path, check=True, capture_output=True, timeout=120)
    for rank in (0, 1):
        c = scaling_model.read_counts(tmp_path / f"counts.{rank}")
        # 3 messages of 10 doubles and one of 4 ints; 2 allreduces of a double; all-to-alls of 2 doubles and of one
        # int to each rank, of which the other rank's share leaves; an all-to-all-v of 3 doubles for rank 0 and 5
        # for rank 1, of which the other's leave; an all-gather in place of 2 doubles a rank (its receive count
        # stands for the send one); a barrier
        assert c == {"p2p_messages": 4, "p2p_bytes": 3 * 80 + 16, "allreduce_calls": 2, "allreduce_bytes": 16,
                     "alltoall_calls": 2, "alltoall_bytes": 16 + 4, "alltoallv_calls": 1,
                     "alltoallv_bytes": 8 * (5 if rank == 0 else 3), "allgather_calls": 1, "allgather_bytes": 16,
                     "barrier_calls": 1, "barrier_bytes": 0}


@pytest.mark.parametrize("ranks, split, imbalance", [
    (2, (2, 1), 1.0),              # two halves of the 80 x 40 columns
    (64, (16, 4), 1.0),            # 5 x 10 columns each
    (512, (32, 16), 9 * 512 / 3200),  # 2.5 x 2.5 on average: the most loaded rank has 3 x 3
])
def test_the_bed_is_split_in_blocks_of_whole_columns(ranks, split, imbalance):
    px, pz, got = scaling_model.best_decomposition(80, 40, ranks)
    assert (px, pz) == split
    assert got == pytest.approx(imbalance, rel=1e-12)


def test_communication_costs_latency_bandwidth_and_log2_rounds():
    net = {"latency_s": 2e-6, "bandwidth_B_s": 1e9}
    counts = {"p2p_messages": 100, "p2p_bytes": 1e6, "allreduce_calls": 10, "allreduce_bytes": 80,
              "alltoall_calls": 4, "alltoall_bytes": 4096}
    cost = scaling_model.communication(counts, 512, net)
    assert cost["point-to-point"] == pytest.approx(100 * 2e-6 + 1e6 / 1e9)
    assert cost["allreduce"] == pytest.approx(10 * 9 * 2e-6 + 80 / 1e9)      # log2 512 = 9 rounds
    assert cost["alltoall"] == pytest.approx(4 * 511 * 2e-6 + 4096 / 1e9)    # pairwise: one message to each rank


def test_a_block_sends_the_bytes_of_its_lateral_boundary():
    slab = {"p2p_messages": 50, "p2p_bytes": 2 * 180 * 40 * 8.0, "allreduce_calls": 7}
    block = scaling_model.scaled_counts(slab, 80, 180, 40, 16, 4)
    assert block["p2p_messages"] == 100, "four side neighbours instead of two"
    # 2 x 180 x (40/4 + 80/16) faces against a slab's 2 x 180 x 40
    assert block["p2p_bytes"] == pytest.approx(2 * 180 * (10 + 5) * 8.0)
    assert block["allreduce_calls"] == 7
    assert math.isclose(scaling_model.scaled_counts(slab, 80, 180, 40, 8, 1)["p2p_bytes"], slab["p2p_bytes"])
