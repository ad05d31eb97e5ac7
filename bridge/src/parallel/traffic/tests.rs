use super::*;
use crate::mesh::{decompose, structured_box};
use crate::parallel::{all_to_all, gather_to_root, SerialComm, ThreadComm};

/// Run `f` on `n` counted thread ranks; each rank's counts by part when it returns.
fn on_threads(n: usize, f: impl Fn(&Counted<ThreadComm>) + Sync) -> Vec<[Counts; N_PARTS]> {
    std::thread::scope(|scope| {
        let f = &f;
        let handles: Vec<_> = ThreadComm::group(n)
            .into_iter()
            .map(|comm| {
                scope.spawn(move || {
                    let comm = Counted::new(comm);
                    f(&comm);
                    comm.traffic.counts()
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    })
}

/// Only `part` has counts.
fn only(counts: &[Counts; N_PARTS], part: Part) -> Counts {
    for (p, c) in counts.iter().enumerate() {
        if p != part as usize {
            assert_eq!(*c, Counts::default(), "{} counted", PART_NAMES[p]);
        }
    }
    counts[part as usize]
}

/// A box of 6 x 2 x 2 cells cut in three along x: ranks 0 and 2 have one patch of 4 processor faces, rank 1 two.
/// An exchange of k = 3 values a face sends one message per patch of 3 x 8 B a face, and receives as much.
#[test]
fn a_face_exchange_sends_8_k_bytes_a_processor_face_one_message_a_patch() {
    let mesh = structured_box([6, 2, 2], 1.0, [0.0; 3], [false; 3]);
    let rank_of: Vec<i32> = (0..mesh.n_cells()).map(|c| (c % 6 / 2) as i32).collect();
    let parts = decompose(&mesh, &rank_of, 3);
    let counts = on_threads(3, |comm| {
        let part = &parts[comm.rank()].0;
        let send = vec![1.0; 3 * part.n_processor_faces()];
        let mut recv = vec![0.0; send.len()];
        let _averaging = enter(comm, Part::Averaging);
        comm.exchange_faces(part, 3, &send, &mut recv);
    });
    for (rank, (faces, patches)) in [(4, 1), (8, 2), (4, 1)].into_iter().enumerate() {
        assert_eq!(parts[rank].0.n_processor_faces() as u64, faces);
        let bytes = faces * 3 * 8;
        let want = Counts { messages: patches, bytes_sent: bytes, bytes_received: bytes, collectives: 0 };
        assert_eq!(only(&counts[rank], Part::Averaging), want, "rank {rank}");
    }
}

/// Rank r sends r + 1 records of 8 B to the next rank and 5 to itself: the counts exchange is one message of 4 B
/// to each other rank, the records one message to the next rank only (its own block is no message).
#[test]
fn an_all_to_all_counts_its_counts_and_the_non_empty_blocks_to_other_ranks() {
    let counts = on_threads(3, |comm| {
        let r = comm.rank();
        let mut send = vec![Vec::<u64>::new(); 3];
        send[(r + 1) % 3] = vec![7; r + 1];
        send[r] = vec![1; 5];
        let _routing = enter(comm, Part::Routing);
        let got = all_to_all(comm, &send);
        assert_eq!(got[(r + 2) % 3].len(), (r + 2) % 3 + 1);
    });
    for (r, c) in counts.iter().enumerate() {
        let from = (r + 2) % 3 + 1;
        let want = Counts {
            messages: 2 + 1,
            bytes_sent: 2 * 4 + 8 * (r as u64 + 1),
            bytes_received: 2 * 4 + 8 * from as u64,
            collectives: 2,
        };
        assert_eq!(only(c, Part::Routing), want, "rank {r}");
    }
}

/// A reduction of n values: one collective, 8 n B each way, no message counted; a barrier: one collective.
#[test]
fn reductions_are_collectives_of_8_bytes_a_value() {
    let counts = on_threads(2, |comm| {
        let _closures = enter(comm, Part::Closures);
        comm.sum_many(&mut [1.0; 5]);
        comm.max(2.0);
        comm.sum_counts(&mut [1, 2]);
        comm.barrier();
    });
    let want = Counts { messages: 0, bytes_sent: 8 * (5 + 1 + 2), bytes_received: 8 * (5 + 1 + 2), collectives: 4 };
    for c in &counts {
        assert_eq!(only(c, Part::Closures), want);
    }
}

/// A gather to rank 0 of 10 r bytes from rank r: one message from each other rank, rank 0 receives them all.
#[test]
fn a_gather_to_the_root_is_one_message_from_each_other_rank() {
    let counts = on_threads(3, |comm| {
        let _writing = enter(comm, Part::Writing);
        gather_to_root(comm, &vec![0u8; 10 * comm.rank()]);
    });
    let sent = |r: u64| Counts { messages: 1, bytes_sent: 10 * r, ..Counts::default() };
    assert_eq!(only(&counts[0], Part::Writing), Counts { bytes_received: 10 + 20, ..Counts::default() });
    assert_eq!(only(&counts[1], Part::Writing), sent(1));
    assert_eq!(only(&counts[2], Part::Writing), sent(2));
}

/// An all-gather of b bytes: its length and its part to each other rank (no part message when b = 0).
#[test]
fn an_all_gather_sends_the_length_and_the_part_to_each_other_rank() {
    let counts = on_threads(3, |comm| {
        comm.all_gather_bytes(&vec![0u8; 6 * comm.rank()]);
    });
    for (r, c) in counts.iter().enumerate() {
        let others_parts: u64 = (0..3).filter(|&o| o != r).map(|o| 6 * o as u64).sum();
        let want = Counts {
            messages: 2 + if r > 0 { 2 } else { 0 },
            bytes_sent: 2 * (4 + 6 * r as u64),
            bytes_received: 2 * 4 + others_parts,
            collectives: 2,
        };
        assert_eq!(only(c, Part::Other), want, "rank {r}");
    }
}

/// One rank talks to no other: nothing is counted.
#[test]
fn one_rank_counts_nothing() {
    let comm = Counted::new(SerialComm);
    let _routing = enter(&comm, Part::Routing);
    let mut v = [1.0; 3];
    comm.sum_many(&mut v);
    all_to_all(&comm, &[vec![1u64; 4]]);
    gather_to_root(&comm, &[1u8; 4]);
    assert_eq!(comm.traffic.counts(), [Counts::default(); N_PARTS]);
}

/// A part entered inside another gives it back when it ends; an uncounted communicator has no part to set.
#[test]
fn parts_nest() {
    let comm = Counted::new(SerialComm);
    assert_eq!(comm.traffic.part(), Part::Other);
    {
        let _writing = enter(&comm, Part::Writing);
        {
            let _routing = enter(&comm, Part::Routing);
            assert_eq!(comm.traffic.part(), Part::Routing);
        }
        assert_eq!(comm.traffic.part(), Part::Writing);
    }
    assert_eq!(comm.traffic.part(), Part::Other);
    let _none = enter(&SerialComm, Part::Routing);
    assert!(SerialComm.traffic().is_none());
}
