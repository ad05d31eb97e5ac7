use super::*;
use crate::parallel::ThreadComm;
use crate::testing::uniform;

/// Three fluid ranks, rank r holding the slab r <= x <= r + 1 of a box 3 x 1 x 1 m, periodic along x, in cells
/// 0.25 m long; LAMMPS's rank of a grain is its tag modulo 3, whatever its position.
const RANKS: usize = 3;
const CELL: f64 = 0.25;

fn sim_box() -> SimulationBox {
    SimulationBox { lo: [0.0; 3], hi: [3.0, 1.0, 1.0], periodic: [true, false, false] }
}

fn rank_boxes() -> RankBoxes {
    RankBoxes::new((0..RANKS).map(|r| [[r as f64, 0.0, 0.0], [r as f64 + 1.0, 1.0, 1.0]]).collect())
}

/// The local cell of a point in rank r's slab, borders included (a grain on a border is found by both ranks).
fn slab_cell(rank: usize, x: [f64; 3]) -> Option<u32> {
    let s = x[0] - rank as f64;
    ((0.0..=1.0).contains(&s) && (0.0..=1.0).contains(&x[1])).then(|| ((s / CELL) as u32).min(3))
}

fn atom(tag: i32, x: [f64; 3]) -> (i32, [f64; 3]) {
    (tag, x)
}

/// The grains: one crossing to another rank than its owner's, one on the border of ranks 0 and 1, two outside
/// the periodic box on either side, and random ones.
fn grains() -> Vec<(i32, [f64; 3])> {
    let mut g = vec![
        atom(1, [0.5, 0.5, 0.5]),  // owned by rank 1, in rank 0's slab
        atom(2, [1.0, 0.5, 0.5]),  // on the border of ranks 0 and 1
        atom(3, [3.2, 0.5, 0.5]),  // beyond the periodic side: x = 0.2, rank 0
        atom(4, [-0.1, 0.5, 0.5]), // before it: x = 2.9, rank 2
        atom(5, [2.5, 0.5, 0.5]),  // owned by rank 2, in its own slab
    ];
    let mut rnd = uniform(7);
    g.extend((6..60).map(|tag| atom(tag, [5.0 * rnd() - 1.0, rnd(), rnd()])));
    g
}

/// No grain created or at an outlet since the last step, and LAMMPS's count `n` (none: not checked).
fn steady(n: Option<u64>) -> Census<'static> {
    Census { lammps_atoms: n, at_outlet: &|_| false }
}

fn local_atoms(rank: usize, all: &[(i32, [f64; 3])]) -> LocalAtoms {
    let mine: Vec<&(i32, [f64; 3])> = all.iter().filter(|(tag, _)| *tag as usize % RANKS == rank).collect();
    LocalAtoms {
        tag: mine.iter().map(|a| a.0).collect(),
        x: mine.iter().map(|a| a.1).collect(),
        v: mine.iter().map(|a| [f64::from(a.0), 0.0, 0.0]).collect(),
        radius: vec![1e-4; mine.len()],
        mass: vec![2650.0 * sphere_volume(2e-4); mine.len()],
    }
}

/// Route `all` on the thread ranks, `at_outlet(rank, tag)` saying which grains each rank had at an outlet; each
/// rank's routing, or its error.
fn route_with(all: &[(i32, [f64; 3])], at: StepAt, at_outlet: fn(usize, i64) -> bool) -> Vec<Result<Routed>> {
    let boxes = rank_boxes();
    std::thread::scope(|scope| {
        let handles: Vec<_> = ThreadComm::group(RANKS)
            .into_iter()
            .enumerate()
            .map(|(rank, comm)| {
                let boxes = &boxes;
                scope.spawn(move || {
                    let owned = owned_grains(&local_atoms(rank, all), Some(&sim_box()))?;
                    let mut timers = Timers::default();
                    let locate = |g: &GrainState| slab_cell(rank, g.x);
                    let census =
                        Census { lammps_atoms: Some(all.len() as u64), at_outlet: &|tag| at_outlet(rank, tag) };
                    let routed = route(&comm, boxes, &owned, at, locate, &census, &mut timers)?;
                    assert_eq!(routed.owned, all.len() as u64, "the grains LAMMPS owns over all ranks");
                    Ok(routed)
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    })
}

/// Route `all` on the thread ranks, none created or at an outlet; each rank's particles, or its error.
fn route_on_threads(all: &[(i32, [f64; 3])], at: StepAt) -> Vec<Result<Particles>> {
    route_with(all, at, |_, _| false)
        .into_iter()
        .map(|r| {
            r.map(|routed| {
                assert!(routed.leaving.is_empty());
                routed.particles
            })
        })
        .collect()
}

/// A grain outside the mesh that a rank had in a cell on an outlet patch at the last step has left through it:
/// every rank lists it as leaving, none couples it, and the count check counts it; a second one outside that no
/// rank had at an outlet is the error, named on every rank.
#[test]
fn grains_leaving_through_an_outlet_are_counted() {
    let at = StepAt { step: 7, time: 0.5 };
    let mut all = grains();
    all[10].1 = [1.5, 2.0, 0.5]; // above every slab (tag 11, owned by rank 2); rank 1 had it at the outlet
    for routed in route_with(&all, at, |rank, tag| rank == 1 && tag == 11) {
        let routed = routed.unwrap();
        assert_eq!(routed.leaving.iter().map(|g| g.tag).collect::<Vec<_>>(), [11]);
        assert_eq!(routed.leaving[0].x, [1.5, 2.0, 0.5]);
        assert!(!routed.particles.tag.contains(&11));
    }
    all[11].1 = [2.5, 2.0, 0.5]; // tag 12, outside too, at no outlet
    for result in route_with(&all, at, |rank, tag| rank == 1 && tag == 11) {
        let e = result.err().expect("grain 12 left the mesh elsewhere").to_string();
        assert_eq!(e, "particle 12: at [2.5, 2.0, 0.5] m, outside the fluid mesh at CFD step 7 (t = 0.5 s)");
    }
}

/// Every grain is coupled exactly once, by the lowest rank whose cells hold its position mapped into the periodic
/// box, with the cell there, its state, and the LAMMPS rank its force must go back to.
#[test]
fn grains_cross_borders_wrap_and_are_coupled_once() {
    let all = grains();
    let parts: Vec<Particles> =
        route_on_threads(&all, StepAt { step: 3, time: 0.1 }).into_iter().map(|p| p.unwrap()).collect();
    let mut coupled: Vec<i32> = parts.iter().flat_map(|p| p.tag.iter().copied()).collect();
    coupled.sort_unstable();
    assert_eq!(coupled, (1..60).collect::<Vec<i32>>(), "each grain once");
    for (rank, p) in parts.iter().enumerate() {
        assert!(p.tag.windows(2).all(|w| w[0] < w[1]), "sorted by tag");
        for i in 0..p.len() {
            let x = sim_box().wrap(all[(p.tag[i] - 1) as usize].1);
            assert_eq!(p.x[i], x);
            let lowest = (0..RANKS).find(|&r| slab_cell(r, x).is_some()).unwrap();
            assert_eq!(rank, lowest, "grain {} at {x:?}", p.tag[i]);
            assert_eq!(Some(p.cell[i]), slab_cell(rank, x));
            assert_eq!(p.lammps_rank[i] as usize, p.tag[i] as usize % RANKS);
            assert_eq!(p.v[i], [f64::from(p.tag[i]), 0.0, 0.0]);
            assert!((p.d[i] - 2e-4).abs() < 1e-18 && (p.rho[i] - 2650.0).abs() < 1e-9);
        }
    }
    let on = |tag: i32| parts.iter().position(|p| p.tag.contains(&tag)).unwrap();
    assert_eq!((on(1), on(2), on(3), on(4), on(5)), (0, 0, 0, 2, 2));
    let p0 = &parts[0];
    let k = p0.tag.iter().position(|&t| t == 3).unwrap();
    assert!((p0.x[k][0] - 0.2).abs() < 1e-12, "wrapped: {:?}", p0.x[k]);
}

/// A grain outside every rank's mesh, or inside a rank's box but in none of its cells, is an error that names it,
/// its position, the step and the time, on every rank (none is left waiting in a collective).
#[test]
fn a_grain_outside_the_mesh_is_named() {
    let at = StepAt { step: 7, time: 0.5 };
    let mut all = grains();
    all[10].1 = [1.5, 2.0, 0.5]; // above every slab (tag 11, owned by rank 2)
    for result in route_on_threads(&all, at) {
        let e = result.unwrap_err().to_string();
        assert_eq!(e, "particle 11: at [1.5, 2.0, 0.5] m, outside the fluid mesh at CFD step 7 (t = 0.5 s)");
    }
}

/// The held forces go back to the LAMMPS rank of each grain, whichever fluid rank coupled it.
#[test]
fn forces_reach_the_owner_ranks() {
    let all = grains();
    let boxes = rank_boxes();
    std::thread::scope(|scope| {
        for (rank, comm) in ThreadComm::group(RANKS).into_iter().enumerate() {
            let (all, boxes) = (&all, &boxes);
            scope.spawn(move || {
                let local = local_atoms(rank, all);
                let owned = owned_grains(&local, Some(&sim_box())).unwrap();
                let at = StepAt { step: 0, time: 0.0 };
                let mut timers = Timers::default();
                let locate = |g: &GrainState| slab_cell(rank, g.x);
                let p = route(&comm, boxes, &owned, at, locate, &steady(None), &mut timers).unwrap().particles;
                let held: Vec<HeldForce> = p
                    .tag
                    .iter()
                    .map(|&t| HeldForce { force: [f64::from(t), rank as f64, 0.0], ..Default::default() })
                    .collect();
                let table = ForceTable::default();
                reply(&comm, &p, &held, &table);
                let mut out = vec![HeldForce::default(); local.tag.len()];
                table.lookup(&local.tag, &mut out, None).unwrap();
                for (tag, h) in local.tag.iter().zip(&out) {
                    assert_eq!(h.force[0], f64::from(*tag));
                }
            });
        }
    });
}

#[test]
fn count_mismatch_names_the_step_and_counts() {
    assert!(check_count(3, 10, 10, 10).is_ok());
    let msg = check_count(7, 10, 10, 9).unwrap_err().to_string();
    assert!(msg.contains("CFD step 7") && msg.contains("10 atoms") && msg.contains("coupled 9"), "{msg}");
}

#[test]
fn non_finite_particle_state_names_the_tag() {
    let local = LocalAtoms {
        tag: vec![42],
        x: vec![[f64::NAN, 0.0, 0.0]],
        v: vec![[0.0; 3]],
        radius: vec![1e-4],
        mass: vec![1e-8],
    };
    let msg = owned_grains(&local, None).unwrap_err().to_string();
    assert!(msg.starts_with("particle 42: non-finite"), "{msg}");
}

/// The routing's traffic, countable by hand: two ranks, rank r's mesh the slab r <= x <= r + 1; rank 0 owns N
/// grains, all in rank 1's slab, rank 1 none. Rank 0 sends exactly N GrainState records to rank 1, which answers
/// with N cells (i32) and gets N acceptances (u8); each of the three all-to-alls exchanges its counts first (4 B to
/// the other rank), and the check of the global counts sums 3 u64. The forces come back as N ForceReply records.
/// The location, which finds the cells, sends nothing.
#[test]
fn routing_counts_the_records_it_sends() {
    use crate::io::timing::Stopwatch;
    use crate::parallel::{traffic::Counts, Comm, Counted, Part};
    const N: u64 = 5;
    let boxes = RankBoxes::new(vec![[[0.0; 3], [1.0; 3]], [[1.0, 0.0, 0.0], [2.0, 1.0, 1.0]]]);
    let counts: Vec<_> = std::thread::scope(|scope| {
        let handles: Vec<_> = ThreadComm::group(2)
            .into_iter()
            .enumerate()
            .map(|(rank, comm)| {
                let boxes = &boxes;
                scope.spawn(move || {
                    let comm = Counted::new(comm);
                    let all: Vec<_> = (1..=N as i32).map(|t| (t, [1.1 + 0.1 * f64::from(t), 0.5, 0.5])).collect();
                    let mine = if rank == 0 { all.as_slice() } else { &[] };
                    let local = LocalAtoms {
                        tag: mine.iter().map(|a| a.0).collect(),
                        x: mine.iter().map(|a| a.1).collect(),
                        v: vec![[0.0; 3]; mine.len()],
                        radius: vec![1e-4; mine.len()],
                        mass: vec![1e-8; mine.len()],
                    };
                    let owned = owned_grains(&local, None).unwrap();
                    let (at, mut timers) = (StepAt { step: 0, time: 0.0 }, Timers::default());
                    let locate = |g: &GrainState| slab_cell(rank, g.x);
                    let p = route(&comm, boxes, &owned, at, locate, &steady(Some(N)), &mut timers).unwrap().particles;
                    assert_eq!(p.len() as u64, if rank == 1 { N } else { 0 });
                    let routed = comm.traffic().unwrap().counts();
                    let clock = Stopwatch::start(&comm, SediTimer::Routing);
                    reply(&comm, &p, &vec![HeldForce::default(); p.len()], &ForceTable::default());
                    clock.stop(&mut timers);
                    assert_eq!(comm.traffic().unwrap().part(), Part::Other);
                    (routed, comm.traffic().unwrap().counts())
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let (routing, location) = (Part::Routing as usize, Part::Location as usize);
    let (grain, reply_size) = (std::mem::size_of::<GrainState>() as u64, std::mem::size_of::<ForceReply>() as u64);
    assert_eq!(grain, 72);
    // the sums: owned, coupled, outside the mesh (3 counts)
    let (counts_exchanges, sums) = (3 * 4, 3 * 8);
    let rank0 = Counts {
        messages: 3 + 2,
        bytes_sent: counts_exchanges + N * grain + N + sums,
        bytes_received: counts_exchanges + 4 * N + sums,
        collectives: 3 * 2 + 1,
    };
    let rank1 = Counts {
        messages: 3 + 1,
        bytes_sent: counts_exchanges + 4 * N + sums,
        bytes_received: counts_exchanges + N * grain + N + sums,
        collectives: 3 * 2 + 1,
    };
    assert_eq!(counts[0].0[routing], rank0);
    assert_eq!(counts[1].0[routing], rank1);
    // The reply: the counts both ways, then N records from rank 1 to rank 0.
    let plus = |c: Counts, messages, sent, received| Counts {
        messages: c.messages + messages,
        bytes_sent: c.bytes_sent + sent,
        bytes_received: c.bytes_received + received,
        collectives: c.collectives + 2,
    };
    assert_eq!(counts[0].1[routing], plus(rank0, 1, 4, 4 + N * reply_size));
    assert_eq!(counts[1].1[routing], plus(rank1, 2, 4 + N * reply_size, 4));
    for (routed, all) in &counts {
        for (p, (a, b)) in routed.iter().zip(all).enumerate() {
            if p != routing {
                assert_eq!((*a, *b), (Counts::default(), Counts::default()), "part {p}");
            }
        }
        assert_eq!(all[location], Counts::default());
    }
}

/// The lost grains' causes: through a fixed face of the box within the step, or, staying inside at their last
/// velocity, a force that overshot; the first three are named.
#[test]
fn lost_grains_are_named_with_their_likely_cause() {
    let sim_box = SimulationBox { lo: [0.0; 3], hi: [1.0; 3], periodic: [true, false, false] };
    let grain = |tag, x: [f64; 3], v: [f64; 3]| LostGrain { tag, x, v };
    let lost = [
        grain(4, [0.5, 0.99, 0.5], [0.0, 2.0, 0.0]),
        grain(7, [0.5, 0.5, 0.5], [0.0, 0.0, 0.0]),
        // through the periodic x: not an exit
        grain(9, [0.99, 0.5, 0.5], [5.0, 0.0, 0.0]),
        grain(11, [0.5, 0.5, 0.01], [0.0, 0.0, -1.0]),
    ];
    let at = StepAt { step: 12, time: 0.5 };
    let msg = lost_grains_error(at, 20, 16, &lost, &sim_box, 0.1).to_string();
    assert!(msg.contains("CFD step 12 (t = 0.5 s): LAMMPS lost 4 of its 20 grains"), "{msg}");
    assert!(msg.contains("grain 4 (last coupled at x = [0.5, 0.99, 0.5] m, v = [0.0, 2.0, 0.0] m/s: at that velocity it left through the upper y boundary of LAMMPS's box (1 m)"), "{msg}");
    assert!(msg.contains("grain 7 (") && msg.contains("grain 9 (") && !msg.contains("grain 11 ("), "{msg}");
    assert_eq!(msg.matches("it was inside the box").count(), 2, "{msg}");
    assert!(msg.ends_with(", and 1 more"), "{msg}");
}
