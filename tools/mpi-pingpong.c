/* sediFoamRs: this machine's MPI latency and bandwidth between two ranks, and an allreduce's time, for the
   scaling model (scripts/bench-model). Run alone on the cores: it times.
   SPDX-License-Identifier: GPL-3.0-or-later

   Prints one line of JSON from rank 0: latency_s (half the round trip of an 8-byte message), bandwidth_B_s (a
   4 MiB message's bytes over half its round trip), allreduce_s (one 8-byte MPI_Allreduce over all ranks). */

#include <mpi.h>
#include <stdio.h>
#include <stdlib.h>

static double round_trip(char *buf, int bytes, int reps, int rank)
{
    MPI_Barrier(MPI_COMM_WORLD);
    double start = MPI_Wtime();
    for (int i = 0; i < reps; i++) {
        if (rank == 0) {
            MPI_Send(buf, bytes, MPI_BYTE, 1, 0, MPI_COMM_WORLD);
            MPI_Recv(buf, bytes, MPI_BYTE, 1, 0, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
        } else if (rank == 1) {
            MPI_Recv(buf, bytes, MPI_BYTE, 0, 0, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
            MPI_Send(buf, bytes, MPI_BYTE, 0, 0, MPI_COMM_WORLD);
        }
    }
    return (MPI_Wtime() - start) / reps;
}

int main(int argc, char **argv)
{
    MPI_Init(&argc, &argv);
    int rank = 0, n = 0;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &n);
    if (n < 2) {
        if (rank == 0) fprintf(stderr, "mpi-pingpong: needs at least 2 ranks\n");
        MPI_Abort(MPI_COMM_WORLD, 2);
    }
    const int large = 4 << 20;
    char *buf = calloc(large, 1);
    round_trip(buf, 8, 1000, rank); /* warm-up */
    double small = round_trip(buf, 8, 20000, rank);
    round_trip(buf, large, 5, rank);
    double big = round_trip(buf, large, 50, rank);
    double x = 1.0, y = 0.0;
    for (int i = 0; i < 1000; i++) MPI_Allreduce(&x, &y, 1, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
    MPI_Barrier(MPI_COMM_WORLD);
    double start = MPI_Wtime();
    const int reps = 20000;
    for (int i = 0; i < reps; i++) MPI_Allreduce(&x, &y, 1, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
    double allreduce = (MPI_Wtime() - start) / reps;
    if (rank == 0)
        printf("{\"ranks\": %d, \"latency_s\": %.4g, \"bandwidth_B_s\": %.4g, \"allreduce_s\": %.4g}\n", n,
               small / 2, large / (big / 2), allreduce);
    free(buf);
    MPI_Finalize();
    return 0;
}
