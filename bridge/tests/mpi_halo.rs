//! The MPI halo in production form: a mesh split between two MPI ranks (started by mpirun from this test),
//! smoothed through `MpiComm` by both schemes, against the serial smoothing of the whole mesh.

use sedibridge::averaging::{Smoother, Smoothing};
use sedibridge::mesh::{decompose, structured_box};
use sedibridge::parallel::{Comm, MpiComm, SerialComm};
use std::process::Command;

const CHILD: &str = "SEDIBRIDGE_MPI_CHILD";

#[test]
fn smoothing_over_mpi_matches_serial() {
    if std::env::var_os(CHILD).is_some() {
        return rank_main();
    }
    let exe = std::env::current_exe().unwrap();
    let mut cmd = Command::new("mpirun");
    if unsafe { libc::geteuid() } == 0 {
        cmd.arg("--allow-run-as-root");
    }
    let out = cmd
        .args(["--oversubscribe", "-np", "2"])
        .arg(exe)
        .args(["--exact", "smoothing_over_mpi_matches_serial", "--nocapture", "--test-threads", "1"])
        .env(CHILD, "1")
        .output()
        .expect("mpirun (openmpi-bin) runs");
    let text = String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "the ranks failed:\n{text}");
    assert_eq!(text.matches("rank checks passed").count(), 2, "{text}");
}

fn rank_main() {
    let universe = mpi::initialize().expect("MPI starts");
    use mpi::topology::Communicator;
    let world = universe.world();
    let (rank, size) = (world.rank(), world.size());
    assert_eq!(size, 2);
    let h = 1e-3;
    let mesh = structured_box([10, 12, 8], h, [0.0; 3], [true, false, true]);
    // cyclic in x and z; split along x so that the cyclic x faces cross between the ranks too
    let rank_of: Vec<i32> = mesh.centres().iter().map(|c| (c[0] > 5.0 * h) as i32).collect();
    let phi0: Vec<f64> = (0..mesh.n_cells()).map(|i| if i % 7 == 0 { (i % 13) as f64 } else { 0.0 }).collect();
    let parts = decompose(&mesh, &rank_of, 2);
    let (part, ids) = &parts[rank as usize];
    let halo = MpiComm::new(world.duplicate());
    // both schemes: backward Euler, and the Chebyshev series (whose bound of the spectrum is the ranks' maximum)
    for s in [Smoothing::isotropic(3.0 * h, 6, 1e-12), Smoothing::chebyshev(3.0 * h, 1e-12)] {
        let mut serial = phi0.clone();
        Smoother::new(&mesh, &s).unwrap().smooth(&mesh, &SerialComm, &mut serial).unwrap();
        let mut phi: Vec<f64> = ids.iter().map(|&c| phi0[c]).collect();
        Smoother::new(part, &s).unwrap().smooth(part, &halo, &mut phi).unwrap();

        let local_total: f64 = phi.iter().zip(part.volumes()).map(|(p, v)| p * v).sum();
        let total = halo.sum(local_total);
        let before: f64 = phi0.iter().zip(mesh.volumes()).map(|(p, v)| p * v).sum();
        assert!(
            (total - before).abs() <= 1e-12 * before,
            "rank {rank}, {:?}: total {total}, before {before}",
            s.scheme
        );
        let peak = serial.iter().cloned().fold(0.0, f64::max);
        for (k, &c) in ids.iter().enumerate() {
            assert!(
                (phi[k] - serial[c]).abs() < 1e-9 * peak,
                "rank {rank}, {:?}, cell {c}: {} vs {}",
                s.scheme,
                phi[k],
                serial[c]
            );
        }
    }
    println!("rank {rank}: {} cells, {} processor faces; rank checks passed", part.n_cells(), part.n_processor_faces());
}
