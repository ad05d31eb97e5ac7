use super::*;

#[test]
fn snapshot_round_trips_and_names_missing_data() {
    let dir = std::env::temp_dir().join(format!("sedi-snapshot-test-{}", std::process::id()));
    let path = dir.join("run.h5");
    let info = RunInfo {
        sim_box: SimulationBox { lo: [0.0; 3], hi: [1.0, 2.0, 3.0], periodic: [true, false, true] },
        gravity: [0.0, -9.81, 0.0],
    };
    let p = ParticleSnapshot {
        tag: vec![1, 2],
        kind: vec![1, 2],
        d: vec![1e-3, 2e-3],
        density: vec![2650.0; 2],
        x: vec![[0.1, 0.2, 0.3], [0.4, 0.5, 0.6]],
        v: vec![[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        fluid_force: vec![[0.0; 3]; 2],
        contacts: vec![1, 1],
    };
    let c = Contacts {
        ids: vec![[2, 1]],
        normal_force: vec![[0.0, 1.0, 0.0]],
        tangential_force: vec![[0.0; 3]],
        branch: vec![[0.3, 0.3, 0.3]],
    };
    let mut w = SnapshotWriter::create(&path, &info).unwrap();
    w.write(0.5, 10, &p, None, Some(&c)).unwrap();
    w.write(1.0, 20, &p, None, None).unwrap();
    drop(w);
    let r = SnapshotReader::open(&path).unwrap();
    assert_eq!(r.times(), &[0.5, 1.0]);
    assert_eq!(r.info().unwrap(), info);
    assert_eq!(r.particles(1).unwrap(), p);
    assert_eq!(r.contacts(0).unwrap(), Some(c));
    assert_eq!(r.contacts(1).unwrap(), None);
    assert!(r.mesh().unwrap().is_none());
    let msg = r.particles(2).unwrap_err().to_string();
    assert!(msg.contains("snapshot 2") && msg.contains("has 2 snapshots"), "{msg}");
    let xmf = std::fs::read_to_string(path.with_extension("xmf")).unwrap();
    assert!(xmf.contains("run.h5:/snapshots/000001/particles/x"), "{xmf}");
    std::fs::remove_dir_all(dir).ok();
}
