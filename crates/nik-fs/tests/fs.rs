//! The output-file rules of nik-fs, on real files.

use std::fs;
use std::path::Path;

use nik_fs::{FsError, OutputSet, check_output, create_new, write, write_with};

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn write_replaces_the_whole_file_and_leaves_no_temporary() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("a.txt");
    write(&p, b"first").unwrap();
    write(&p, b"second, longer").unwrap();
    assert_eq!(fs::read(&p).unwrap(), b"second, longer");
    assert_eq!(names(dir.path()), ["a.txt"]);
}

#[test]
fn a_failing_fill_leaves_the_old_file_and_nothing_else() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("a.txt");
    write(&p, b"old").unwrap();
    let err = write_with(&p, |f| {
        use std::io::Write;
        f.write_all(b"half").unwrap();
        Err(FsError::NoFileName { path: "x".into() })
    })
    .unwrap_err();
    assert!(matches!(err, FsError::NoFileName { .. }));
    assert_eq!(fs::read(&p).unwrap(), b"old");
    assert_eq!(names(dir.path()), ["a.txt"]);
}

#[cfg(unix)]
#[test]
fn out_that_is_a_fifo_device_socket_or_directory_is_refused_not_replaced() {
    use std::os::unix::fs::FileTypeExt;
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("fifo");
    let ok = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap();
    assert!(ok.success());
    let sock = dir.path().join("sock");
    let _listener = std::os::unix::net::UnixListener::bind(&sock).unwrap();
    let sub = dir.path().join("sub");
    fs::create_dir(&sub).unwrap();
    let mut cases = vec![
        (fifo.clone(), "a FIFO"),
        (sock.clone(), "a socket"),
        (sub.clone(), "a directory"),
    ];
    // A device node of our own (never the system's: a regression would
    // replace it), where mknod is allowed (root).
    let dev = dir.path().join("null");
    let made = std::process::Command::new("mknod")
        .args([dev.as_os_str(), "c".as_ref(), "1".as_ref(), "3".as_ref()])
        .status()
        .is_ok_and(|s| s.success());
    if made {
        cases.push((dev.clone(), "a character device"));
    } else {
        eprintln!("note: mknod not permitted here; the device-node case is not run");
    }
    for (path, kind) in cases {
        let err = write(&path, b"x").unwrap_err();
        assert!(matches!(err, FsError::NotRegular { .. }), "{err}");
        let msg = err.to_string();
        assert!(
            msg.contains(kind) && msg.contains(&*path.to_string_lossy()),
            "{msg}"
        );
        assert!(check_output(&path, &[]).is_err());
    }
    assert!(fs::symlink_metadata(&fifo).unwrap().file_type().is_fifo());
    if made {
        assert!(
            fs::symlink_metadata(&dev)
                .unwrap()
                .file_type()
                .is_char_device()
        );
    }
    assert!(sub.is_dir());
    let mut want = vec!["fifo", "sock", "sub"];
    if made {
        want.insert(1, "null");
    }
    assert_eq!(names(dir.path()), want);
}

#[cfg(unix)]
#[test]
fn a_symlink_is_followed_and_stays_a_link() {
    let dir = tempfile::tempdir().unwrap();
    let real_dir = dir.path().join("real");
    fs::create_dir(&real_dir).unwrap();
    let real = real_dir.join("v3.nikm");
    fs::write(&real, b"old").unwrap();
    let link = dir.path().join("latest.nikm");
    std::os::unix::fs::symlink(&real, &link).unwrap();
    write(&link, b"new").unwrap();
    assert!(
        fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    assert_eq!(fs::read(&real).unwrap(), b"new");
    assert_eq!(names(&real_dir), ["v3.nikm"]);
    // A link to a non-file is refused like the non-file.
    let fifo = dir.path().join("fifo");
    assert!(
        std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success()
    );
    let to_fifo = dir.path().join("fifo-link");
    std::os::unix::fs::symlink(&fifo, &to_fifo).unwrap();
    let err = write(&to_fifo, b"x").unwrap_err();
    assert!(err.to_string().contains("FIFO"), "{err}");
}

#[cfg(unix)]
#[test]
fn a_dangling_symlink_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let link = dir.path().join("l");
    std::os::unix::fs::symlink(dir.path().join("nowhere"), &link).unwrap();
    let err = write(&link, b"x").unwrap_err();
    assert!(matches!(err, FsError::DanglingLink { .. }), "{err}");
    assert!(!dir.path().join("nowhere").exists());
}

#[cfg(unix)]
#[test]
fn an_output_that_is_an_input_is_refused_through_any_link() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("X.csv");
    fs::write(&data, b"x,y,z\n").unwrap();
    let sym = dir.path().join("sym.csv");
    std::os::unix::fs::symlink(&data, &sym).unwrap();
    let hard = dir.path().join("hard.csv");
    fs::hard_link(&data, &hard).unwrap();
    let dotted = dir.path().join(".").join("X.csv");
    for out in [&data, &sym, &hard, &dotted] {
        let mut set = OutputSet::new();
        set.input(&data).unwrap();
        let err = set.stage(out, b"model").unwrap_err();
        assert!(matches!(err, FsError::IsInput { .. }), "{err}");
        assert!(err.to_string().contains("X.csv"), "{err}");
        assert!(check_output(out, &[data.as_path()]).is_err());
    }
    assert_eq!(fs::read(&data).unwrap(), b"x,y,z\n");
    // A missing input cannot clash with anything.
    let mut set = OutputSet::new();
    set.input(dir.path().join("absent")).unwrap();
    set.stage(dir.path().join("absent2"), b"ok").unwrap();
}

#[test]
fn an_output_set_writes_nothing_when_a_later_file_fails() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("m.nikm");
    fs::write(&model, b"old model").unwrap();
    {
        let mut set = OutputSet::new();
        set.stage(&model, b"new model").unwrap();
        set.stage(dir.path().join("m-history.csv"), b"epoch\n")
            .unwrap();
        let err = set
            .stage_with(dir.path().join("m-training.png"), |_| {
                Err(FsError::NoFileName {
                    path: "render failed".into(),
                })
            })
            .unwrap_err();
        assert!(err.to_string().contains("render failed"));
        // the command returns its error here: the set is dropped
    }
    assert_eq!(fs::read(&model).unwrap(), b"old model");
    assert_eq!(names(dir.path()), ["m.nikm"]);
}

#[test]
fn an_output_set_commits_every_file() {
    let dir = tempfile::tempdir().unwrap();
    let mut set = OutputSet::new();
    set.create_dir_all(dir.path().join("out/deep")).unwrap();
    set.stage(dir.path().join("out/deep/a"), b"a").unwrap();
    set.stage(dir.path().join("out/b"), b"b").unwrap();
    assert_eq!(set.len(), 2);
    let written = set.commit().unwrap();
    assert_eq!(written.len(), 2);
    assert_eq!(fs::read(dir.path().join("out/deep/a")).unwrap(), b"a");
    assert_eq!(names(&dir.path().join("out")), ["b", "deep"]);
}

#[test]
fn a_failed_rename_during_commit_puts_the_earlier_files_back() {
    let dir = tempfile::tempdir().unwrap();
    let first = dir.path().join("first");
    fs::write(&first, b"old").unwrap();
    let sub = dir.path().join("sub");
    fs::create_dir(&sub).unwrap();
    let mut set = OutputSet::new();
    set.stage(&first, b"new").unwrap();
    set.stage(dir.path().join("fresh"), b"fresh").unwrap();
    set.stage(sub.join("last"), b"last").unwrap();
    // The last file's directory (with its staged file) disappears.
    fs::remove_dir_all(&sub).unwrap();
    assert!(set.commit().is_err());
    assert_eq!(fs::read(&first).unwrap(), b"old");
    assert_eq!(names(dir.path()), ["first"]);
}

#[test]
fn directories_an_uncommitted_set_created_are_removed() {
    let dir = tempfile::tempdir().unwrap();
    {
        let mut set = OutputSet::new();
        set.create_dir_all(dir.path().join("a/b/c")).unwrap();
        set.stage(dir.path().join("a/b/c/x"), b"x").unwrap();
    }
    assert!(names(dir.path()).is_empty());
    let file = dir.path().join("file");
    fs::write(&file, b"").unwrap();
    let err = OutputSet::new().create_dir_all(&file).unwrap_err();
    assert!(matches!(err, FsError::NotADirectory { .. }), "{err}");
}

#[test]
fn staging_one_file_twice_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let mut set = OutputSet::new();
    set.stage(dir.path().join("a"), b"1").unwrap();
    let err = set.stage(dir.path().join(".").join("a"), b"2").unwrap_err();
    assert!(matches!(err, FsError::Duplicate { .. }), "{err}");
}

#[test]
fn create_new_never_replaces() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("claim");
    assert!(create_new(&p, b"one").unwrap());
    assert!(!create_new(&p, b"two").unwrap());
    assert_eq!(fs::read(&p).unwrap(), b"one");
    assert_eq!(names(dir.path()), ["claim"]);
}

#[cfg(unix)]
#[test]
fn a_replaced_file_keeps_its_permissions() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("script");
    fs::write(&p, b"old").unwrap();
    fs::set_permissions(&p, fs::Permissions::from_mode(0o750)).unwrap();
    write(&p, b"new").unwrap();
    assert_eq!(
        fs::metadata(&p).unwrap().permissions().mode() & 0o777,
        0o750
    );
}

#[test]
fn errors_convert_to_io_errors_with_their_message() {
    let e = FsError::NotRegular {
        path: "/dev/full".into(),
        kind: "a character device",
    };
    let io: std::io::Error = e.into();
    assert!(io.to_string().contains("/dev/full"), "{io}");
    assert!(io.get_ref().unwrap().downcast_ref::<FsError>().is_some());
    let missing = write(Path::new("/nonexistent-dir-nik/x"), b"").unwrap_err();
    assert!(matches!(missing, FsError::Io { .. }), "{missing}");
    assert!(
        missing.to_string().contains("nonexistent-dir-nik"),
        "{missing}"
    );
}
