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

/// A reader sees whole snapshots only: the writer's next snapshot waits until an open reader is dropped, and
/// a reader opened while a snapshot is being written waits until it is whole.
#[test]
fn a_reader_and_the_run_writing_the_file_take_turns() {
    use std::sync::mpsc;
    use std::time::Duration;
    let dir = std::env::temp_dir().join(format!("sedi-snapshot-watch-{}", std::process::id()));
    let path = dir.join("run.h5");
    let info = RunInfo {
        sim_box: SimulationBox { lo: [0.0; 3], hi: [1.0; 3], periodic: [false; 3] },
        gravity: [0.0, -9.81, 0.0],
    };
    let p = ParticleSnapshot {
        tag: vec![1],
        kind: vec![1],
        d: vec![1e-3],
        density: vec![2650.0],
        x: vec![[0.5; 3]],
        v: vec![[0.0; 3]],
        fluid_force: vec![[0.0; 3]],
        contacts: vec![0],
    };
    let mut w = SnapshotWriter::create(&path, &info).unwrap();
    w.write(0.5, 10, &p, None, None).unwrap();
    let reader = SnapshotReader::open(&path).unwrap();
    assert_eq!(reader.times(), &[0.5]);

    let (done, finished) = mpsc::channel();
    let writer = {
        let p = p.clone();
        std::thread::spawn(move || {
            w.write(1.0, 20, &p, None, None).unwrap();
            done.send(()).unwrap();
            w
        })
    };
    std::thread::sleep(Duration::from_millis(300));
    assert!(finished.try_recv().is_err(), "the run wrote a snapshot while a reader had the file open");
    drop(reader);
    finished.recv_timeout(Duration::from_secs(20)).expect("the run went on once the reader closed the file");
    let w = writer.join().unwrap();

    // a snapshot being written (its lock held): the reader waits for it
    let writing = SnapshotLock::exclusive(&path).unwrap();
    let (opened, got) = mpsc::channel();
    let path2 = path.clone();
    let reader = std::thread::spawn(move || opened.send(SnapshotReader::open(&path2).unwrap().times().to_vec()));
    std::thread::sleep(Duration::from_millis(300));
    assert!(got.try_recv().is_err(), "a reader opened the file in the middle of a snapshot");
    drop(writing);
    assert_eq!(got.recv_timeout(Duration::from_secs(20)).unwrap(), vec![0.5, 1.0]);
    reader.join().unwrap().unwrap();
    drop(w);
    std::fs::remove_dir_all(&dir).unwrap();
}
