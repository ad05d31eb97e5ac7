/* sediFoamRs: a count of every MPI call a process makes, for the scaling model (scripts/bench-model).
   SPDX-License-Identifier: GPL-3.0-or-later

   Preloaded into the ranks of a run (mpirun -x LD_PRELOAD=build/lib/libsedi_mpi_counts.so -x SEDI_MPI_COUNTS=DIR),
   it wraps the point-to-point sends and the collectives through MPI's profiling interface (PMPI_*) and, at
   MPI_Finalize, writes DIR/counts.<rank>: the messages and bytes this rank sent point to point, and for each kind
   of collective its calls and the bytes this rank gave it (count x type size of its send buffer, or of its
   receive buffer where MPI_IN_PLACE stands for it; of an all-to-all, the shares for the other ranks only; a
   broadcast's bytes on every rank). Calls without a wrapper here go uncounted: persistent requests (MPI_Send_init,
   MPI_Start), MPI_Alltoallw, one-sided and neighbourhood calls. It counts the
   calls of OpenFOAM, LAMMPS and the bridge alike (the bridge's own are in its traffic file as well); the
   difference of two runs of different lengths gives the counts per step without the set-up's. Nothing is timed:
   the counts hold whatever else shares the cores. */

#include <mpi.h>
#include <stdio.h>
#include <stdlib.h>

enum { ALLREDUCE, REDUCE, BCAST, ALLTOALL, ALLTOALLV, ALLGATHER, ALLGATHERV, GATHER, GATHERV, SCATTER, SCATTERV,
       BARRIER, SCAN, EXSCAN, REDUCE_SCATTER, REDUCE_SCATTER_BLOCK, IALLREDUCE, IREDUCE, IALLTOALL, IALLTOALLV,
       IALLGATHER, IALLGATHERV, IGATHER, IGATHERV, ISCATTER, ISCATTERV, IBCAST, IBARRIER, KINDS };
static const char *kind_names[KINDS] = {
    "allreduce", "reduce", "bcast", "alltoall", "alltoallv", "allgather", "allgatherv", "gather", "gatherv",
    "scatter", "scatterv", "barrier", "scan", "exscan", "reduce_scatter", "reduce_scatter_block", "iallreduce",
    "ireduce", "ialltoall", "ialltoallv", "iallgather", "iallgatherv", "igather", "igatherv", "iscatter", "iscatterv",
    "ibcast", "ibarrier"};

static long long p2p_messages, p2p_bytes;
static long long calls[KINDS], bytes[KINDS];

static long long size_of(int count, MPI_Datatype type)
{
    int size = 0;
    if (count > 0 && type != MPI_DATATYPE_NULL) PMPI_Type_size(type, &size);
    return (long long)count * size;
}

static void sent(int count, MPI_Datatype type) { p2p_messages++; p2p_bytes += size_of(count, type); }

/* a collective's own share: its send buffer's count and type, or with MPI_IN_PLACE the receive ones */
static long long share(const void *sb, int sc, MPI_Datatype st, int rc, MPI_Datatype rt)
{
    return sb == MPI_IN_PLACE ? size_of(rc, rt) : size_of(sc, st);
}
static void collective(int kind, long long n) { calls[kind]++; bytes[kind] += n; }

/* the bytes a rank gives an all-to-all-v for the other ranks (its own share stays in its memory); with MPI_IN_PLACE
   the receive counts and type stand for the send ones */
static long long sum_counts(const int counts[], MPI_Comm comm, MPI_Datatype type)
{
    if (!counts) return 0;
    int n = 0, me = 0;
    long long total = 0;
    PMPI_Comm_size(comm, &n);
    PMPI_Comm_rank(comm, &me);
    for (int i = 0; i < n; i++)
        if (i != me) total += counts[i];
    return total * size_of(1, type);
}

/* the bytes of an all-to-all's equal shares for the other ranks */
static long long others_share(int count, MPI_Datatype type, MPI_Comm comm)
{
    int n = 0;
    PMPI_Comm_size(comm, &n);
    return size_of(count, type) * (n - 1);
}

int MPI_Send(const void *b, int c, MPI_Datatype t, int d, int tag, MPI_Comm comm)
{ sent(c, t); return PMPI_Send(b, c, t, d, tag, comm); }
int MPI_Ssend(const void *b, int c, MPI_Datatype t, int d, int tag, MPI_Comm comm)
{ sent(c, t); return PMPI_Ssend(b, c, t, d, tag, comm); }
int MPI_Rsend(const void *b, int c, MPI_Datatype t, int d, int tag, MPI_Comm comm)
{ sent(c, t); return PMPI_Rsend(b, c, t, d, tag, comm); }
int MPI_Bsend(const void *b, int c, MPI_Datatype t, int d, int tag, MPI_Comm comm)
{ sent(c, t); return PMPI_Bsend(b, c, t, d, tag, comm); }
int MPI_Isend(const void *b, int c, MPI_Datatype t, int d, int tag, MPI_Comm comm, MPI_Request *r)
{ sent(c, t); return PMPI_Isend(b, c, t, d, tag, comm, r); }
int MPI_Issend(const void *b, int c, MPI_Datatype t, int d, int tag, MPI_Comm comm, MPI_Request *r)
{ sent(c, t); return PMPI_Issend(b, c, t, d, tag, comm, r); }
int MPI_Irsend(const void *b, int c, MPI_Datatype t, int d, int tag, MPI_Comm comm, MPI_Request *r)
{ sent(c, t); return PMPI_Irsend(b, c, t, d, tag, comm, r); }
int MPI_Sendrecv(const void *sb, int sc, MPI_Datatype st, int d, int stag, void *rb, int rc, MPI_Datatype rt,
                 int s, int rtag, MPI_Comm comm, MPI_Status *status)
{ sent(sc, st); return PMPI_Sendrecv(sb, sc, st, d, stag, rb, rc, rt, s, rtag, comm, status); }
int MPI_Sendrecv_replace(void *b, int c, MPI_Datatype t, int d, int stag, int s, int rtag, MPI_Comm comm,
                         MPI_Status *status)
{ sent(c, t); return PMPI_Sendrecv_replace(b, c, t, d, stag, s, rtag, comm, status); }

int MPI_Allreduce(const void *sb, void *rb, int c, MPI_Datatype t, MPI_Op op, MPI_Comm comm)
{ collective(ALLREDUCE, size_of(c, t)); return PMPI_Allreduce(sb, rb, c, t, op, comm); }
int MPI_Reduce(const void *sb, void *rb, int c, MPI_Datatype t, MPI_Op op, int root, MPI_Comm comm)
{ collective(REDUCE, size_of(c, t)); return PMPI_Reduce(sb, rb, c, t, op, root, comm); }
int MPI_Bcast(void *b, int c, MPI_Datatype t, int root, MPI_Comm comm)
{ collective(BCAST, size_of(c, t)); return PMPI_Bcast(b, c, t, root, comm); }
int MPI_Alltoall(const void *sb, int sc, MPI_Datatype st, void *rb, int rc, MPI_Datatype rt, MPI_Comm comm)
{
    collective(ALLTOALL, sb == MPI_IN_PLACE ? others_share(rc, rt, comm) : others_share(sc, st, comm));
    return PMPI_Alltoall(sb, sc, st, rb, rc, rt, comm);
}
int MPI_Alltoallv(const void *sb, const int sc[], const int sd[], MPI_Datatype st, void *rb, const int rc[],
                  const int rd[], MPI_Datatype rt, MPI_Comm comm)
{
    collective(ALLTOALLV, sb == MPI_IN_PLACE ? sum_counts(rc, comm, rt) : sum_counts(sc, comm, st));
    return PMPI_Alltoallv(sb, sc, sd, st, rb, rc, rd, rt, comm);
}
int MPI_Allgather(const void *sb, int sc, MPI_Datatype st, void *rb, int rc, MPI_Datatype rt, MPI_Comm comm)
{ collective(ALLGATHER, share(sb, sc, st, rc, rt)); return PMPI_Allgather(sb, sc, st, rb, rc, rt, comm); }
int MPI_Allgatherv(const void *sb, int sc, MPI_Datatype st, void *rb, const int rc[], const int rd[],
                   MPI_Datatype rt, MPI_Comm comm)
{ collective(ALLGATHERV, sb == MPI_IN_PLACE ? 0 : size_of(sc, st)); return PMPI_Allgatherv(sb, sc, st, rb, rc, rd, rt, comm); }
int MPI_Gather(const void *sb, int sc, MPI_Datatype st, void *rb, int rc, MPI_Datatype rt, int root, MPI_Comm comm)
{ collective(GATHER, share(sb, sc, st, rc, rt)); return PMPI_Gather(sb, sc, st, rb, rc, rt, root, comm); }
int MPI_Gatherv(const void *sb, int sc, MPI_Datatype st, void *rb, const int rc[], const int rd[], MPI_Datatype rt,
                int root, MPI_Comm comm)
{ collective(GATHERV, sb == MPI_IN_PLACE ? 0 : size_of(sc, st)); return PMPI_Gatherv(sb, sc, st, rb, rc, rd, rt, root, comm); }
int MPI_Scatter(const void *sb, int sc, MPI_Datatype st, void *rb, int rc, MPI_Datatype rt, int root, MPI_Comm comm)
{ collective(SCATTER, rb == MPI_IN_PLACE ? size_of(sc, st) : size_of(rc, rt)); return PMPI_Scatter(sb, sc, st, rb, rc, rt, root, comm); }
int MPI_Scatterv(const void *sb, const int sc[], const int sd[], MPI_Datatype st, void *rb, int rc, MPI_Datatype rt,
                 int root, MPI_Comm comm)
{ collective(SCATTERV, rb == MPI_IN_PLACE ? 0 : size_of(rc, rt)); return PMPI_Scatterv(sb, sc, sd, st, rb, rc, rt, root, comm); }
int MPI_Barrier(MPI_Comm comm) { collective(BARRIER, 0); return PMPI_Barrier(comm); }
int MPI_Scan(const void *sb, void *rb, int c, MPI_Datatype t, MPI_Op op, MPI_Comm comm)
{ collective(SCAN, size_of(c, t)); return PMPI_Scan(sb, rb, c, t, op, comm); }
int MPI_Exscan(const void *sb, void *rb, int c, MPI_Datatype t, MPI_Op op, MPI_Comm comm)
{ collective(EXSCAN, size_of(c, t)); return PMPI_Exscan(sb, rb, c, t, op, comm); }
int MPI_Reduce_scatter(const void *sb, void *rb, const int rc[], MPI_Datatype t, MPI_Op op, MPI_Comm comm)
{ collective(REDUCE_SCATTER, sum_counts(rc, comm, t)); return PMPI_Reduce_scatter(sb, rb, rc, t, op, comm); }
int MPI_Iallreduce(const void *sb, void *rb, int c, MPI_Datatype t, MPI_Op op, MPI_Comm comm, MPI_Request *r)
{ collective(IALLREDUCE, size_of(c, t)); return PMPI_Iallreduce(sb, rb, c, t, op, comm, r); }
int MPI_Ialltoall(const void *sb, int sc, MPI_Datatype st, void *rb, int rc, MPI_Datatype rt, MPI_Comm comm,
                  MPI_Request *r)
{
    collective(IALLTOALL, sb == MPI_IN_PLACE ? others_share(rc, rt, comm) : others_share(sc, st, comm));
    return PMPI_Ialltoall(sb, sc, st, rb, rc, rt, comm, r);
}
int MPI_Ialltoallv(const void *sb, const int sc[], const int sd[], MPI_Datatype st, void *rb, const int rc[],
                   const int rd[], MPI_Datatype rt, MPI_Comm comm, MPI_Request *r)
{
    collective(IALLTOALLV, sb == MPI_IN_PLACE ? sum_counts(rc, comm, rt) : sum_counts(sc, comm, st));
    return PMPI_Ialltoallv(sb, sc, sd, st, rb, rc, rd, rt, comm, r);
}
int MPI_Ibcast(void *b, int c, MPI_Datatype t, int root, MPI_Comm comm, MPI_Request *r)
{ collective(IBCAST, size_of(c, t)); return PMPI_Ibcast(b, c, t, root, comm, r); }
int MPI_Ibarrier(MPI_Comm comm, MPI_Request *r) { collective(IBARRIER, 0); return PMPI_Ibarrier(comm, r); }
int MPI_Reduce_scatter_block(const void *sb, void *rb, int rc, MPI_Datatype t, MPI_Op op, MPI_Comm comm)
{
    int n = 0;
    PMPI_Comm_size(comm, &n);
    collective(REDUCE_SCATTER_BLOCK, size_of(rc, t) * (n - 1));
    return PMPI_Reduce_scatter_block(sb, rb, rc, t, op, comm);
}
int MPI_Ireduce(const void *sb, void *rb, int c, MPI_Datatype t, MPI_Op op, int root, MPI_Comm comm, MPI_Request *r)
{ collective(IREDUCE, size_of(c, t)); return PMPI_Ireduce(sb, rb, c, t, op, root, comm, r); }
int MPI_Iallgather(const void *sb, int sc, MPI_Datatype st, void *rb, int rc, MPI_Datatype rt, MPI_Comm comm,
                   MPI_Request *r)
{ collective(IALLGATHER, share(sb, sc, st, rc, rt)); return PMPI_Iallgather(sb, sc, st, rb, rc, rt, comm, r); }
int MPI_Iallgatherv(const void *sb, int sc, MPI_Datatype st, void *rb, const int rc[], const int rd[],
                    MPI_Datatype rt, MPI_Comm comm, MPI_Request *r)
{
    collective(IALLGATHERV, sb == MPI_IN_PLACE ? 0 : size_of(sc, st));
    return PMPI_Iallgatherv(sb, sc, st, rb, rc, rd, rt, comm, r);
}
int MPI_Igather(const void *sb, int sc, MPI_Datatype st, void *rb, int rc, MPI_Datatype rt, int root, MPI_Comm comm,
                MPI_Request *r)
{ collective(IGATHER, share(sb, sc, st, rc, rt)); return PMPI_Igather(sb, sc, st, rb, rc, rt, root, comm, r); }
int MPI_Igatherv(const void *sb, int sc, MPI_Datatype st, void *rb, const int rc[], const int rd[], MPI_Datatype rt,
                 int root, MPI_Comm comm, MPI_Request *r)
{
    collective(IGATHERV, sb == MPI_IN_PLACE ? 0 : size_of(sc, st));
    return PMPI_Igatherv(sb, sc, st, rb, rc, rd, rt, root, comm, r);
}
int MPI_Iscatter(const void *sb, int sc, MPI_Datatype st, void *rb, int rc, MPI_Datatype rt, int root, MPI_Comm comm,
                 MPI_Request *r)
{
    collective(ISCATTER, rb == MPI_IN_PLACE ? size_of(sc, st) : size_of(rc, rt));
    return PMPI_Iscatter(sb, sc, st, rb, rc, rt, root, comm, r);
}
int MPI_Iscatterv(const void *sb, const int sc[], const int sd[], MPI_Datatype st, void *rb, int rc, MPI_Datatype rt,
                  int root, MPI_Comm comm, MPI_Request *r)
{
    collective(ISCATTERV, rb == MPI_IN_PLACE ? 0 : size_of(rc, rt));
    return PMPI_Iscatterv(sb, sc, sd, st, rb, rc, rt, root, comm, r);
}

int MPI_Finalize(void)
{
    const char *dir = getenv("SEDI_MPI_COUNTS");
    int rank = 0;
    PMPI_Comm_rank(MPI_COMM_WORLD, &rank);
    if (dir) {
        char path[4096];
        snprintf(path, sizeof path, "%s/counts.%d", dir, rank);
        FILE *f = fopen(path, "w");
        if (f) {
            fprintf(f, "p2p_messages %lld\np2p_bytes %lld\n", p2p_messages, p2p_bytes);
            for (int k = 0; k < KINDS; k++)
                if (calls[k]) fprintf(f, "%s_calls %lld\n%s_bytes %lld\n", kind_names[k], calls[k], kind_names[k], bytes[k]);
            fclose(f);
        } else {
            fprintf(stderr, "libsedi_mpi_counts: cannot write %s\n", path);
        }
    }
    return PMPI_Finalize();
}
