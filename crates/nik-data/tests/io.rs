//! Parquet and CSV reading and writing.

use std::fs;
use std::io::{Seek, SeekFrom, Write};
use std::path::Path;
use std::sync::Arc;

use nik_data::{DataError, Dataset, DatasetConfig, Sampling, generate, read, write};
use nik_kinematics::preset;
use parquet::basic::{Compression, Repetition, Type as PhysicalType};
use parquet::data_type::DoubleType;
use parquet::file::properties::WriterProperties;
use parquet::file::reader::{FileReader, SerializedFileReader};
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::types::Type;

fn small(seed: u64) -> Dataset {
    let cfg = DatasetConfig {
        sampling: Sampling::Grid {
            points_per_joint: 4,
            samples: 2,
        },
        eps: 0.2,
        seed,
    };
    generate(&preset("sim").unwrap(), &cfg).unwrap()
}

fn bits(d: &Dataset) -> Vec<u64> {
    d.values().iter().map(|v| v.to_bits()).collect()
}

/// Values that stress shortest round-trip printing.
fn awkward() -> Dataset {
    let row = [
        -0.0,
        5e-324,
        f64::MAX,
        0.1 + 0.2,
        -1e-300,
        std::f64::consts::PI,
        1.0,
        123456789.125,
        f64::MIN_POSITIVE,
    ];
    let mut v = row.to_vec();
    v.extend(row.iter().rev());
    Dataset::new(3, v).unwrap()
}

/// A Parquet file with arbitrary DOUBLE columns, OPTIONAL ones (as pandas
/// writes them) when `optional`; `None` values are nulls.
fn write_raw(path: &Path, names: &[&str], columns: &[Vec<Option<f64>>], optional: bool) {
    let rep = if optional {
        Repetition::OPTIONAL
    } else {
        Repetition::REQUIRED
    };
    let fields = names
        .iter()
        .map(|n| {
            Arc::new(
                Type::primitive_type_builder(n, PhysicalType::DOUBLE)
                    .with_repetition(rep)
                    .build()
                    .unwrap(),
            )
        })
        .collect();
    let schema = Arc::new(
        Type::group_type_builder("schema")
            .with_fields(fields)
            .build()
            .unwrap(),
    );
    let file = fs::File::create(path).unwrap();
    let mut w = SerializedFileWriter::new(file, schema, Default::default()).unwrap();
    let mut rg = w.next_row_group().unwrap();
    let mut c = 0;
    while let Some(mut cw) = rg.next_column().unwrap() {
        let vals: Vec<f64> = columns[c].iter().flatten().copied().collect();
        let defs: Vec<i16> = columns[c].iter().map(|v| v.is_some() as i16).collect();
        let defs = optional.then_some(&defs[..]);
        cw.typed::<DoubleType>()
            .write_batch(&vals, defs, None)
            .unwrap();
        cw.close().unwrap();
        c += 1;
    }
    rg.close().unwrap();
    w.close().unwrap();
}

const SIM_COLUMNS: [&str; 9] = ["x", "y", "z", "q1_in", "q2_in", "q3_in", "q1", "q2", "q3"];

fn columns_of(ds: &Dataset) -> Vec<Vec<Option<f64>>> {
    (0..ds.width())
        .map(|c| ds.iter_rows().map(|r| Some(r[c])).collect())
        .collect()
}

#[test]
fn parquet_and_csv_round_trip_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    for ds in [small(3), awkward(), Dataset::new(2, vec![]).unwrap()] {
        for name in ["d.parquet", "d.csv", "UPPER.PARQUET", "Mixed.Csv"] {
            let path = dir.path().join(name);
            write(&ds, &path).unwrap();
            let back = read(&path).unwrap();
            assert_eq!(back.dof(), ds.dof(), "{name}");
            assert_eq!(bits(&back), bits(&ds), "{name}");
        }
    }
    // Nothing but the four files: no temporaries left behind.
    let mut names: Vec<String> = fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    assert_eq!(names, ["Mixed.Csv", "UPPER.PARQUET", "d.csv", "d.parquet"]);
}

#[test]
fn large_parquet_round_trip_on_two_threads() {
    // Big enough for many pages per column, decoded in parallel.
    let ds = generate(&preset("sim").unwrap(), &DatasetConfig::default()).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("sim.parquet");
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    write(&ds, &path).unwrap();
    // Several reads: a race between column readers shows only sometimes.
    for _ in 0..10 {
        let back = pool.install(|| read(&path).unwrap());
        assert_eq!(bits(&back), bits(&ds));
    }
}

#[test]
fn parquet_layout_is_required_snappy_doubles_in_spec_order() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("d.parquet");
    let ds = small(0);
    write(&ds, &path).unwrap();
    let bytes = fs::read(&path).unwrap();
    assert_eq!(&bytes[..4], b"PAR1");
    assert_eq!(&bytes[bytes.len() - 4..], b"PAR1");
    let reader = SerializedFileReader::new(fs::File::open(&path).unwrap()).unwrap();
    let meta = reader.metadata();
    assert_eq!(meta.file_metadata().num_rows(), ds.rows() as i64);
    let schema = meta.file_metadata().schema_descr();
    let names: Vec<&str> = schema.columns().iter().map(|c| c.name()).collect();
    assert_eq!(names, SIM_COLUMNS);
    for c in schema.columns() {
        assert_eq!(c.physical_type(), PhysicalType::DOUBLE);
        assert_eq!(
            c.self_type().get_basic_info().repetition(),
            Repetition::REQUIRED
        );
    }
    for rg in meta.row_groups() {
        assert!(
            rg.columns()
                .iter()
                .all(|c| c.compression() == Compression::SNAPPY)
        );
    }
}

#[test]
fn the_csv_is_a_plain_header_and_shortest_numbers() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("d.csv");
    let ds = Dataset::new(1, vec![0.1, -0.0, 2.0, 1e-7, 0.30000000000000004]).unwrap();
    write(&ds, &path).unwrap();
    assert_eq!(
        fs::read_to_string(&path).unwrap(),
        "x,y,z,q1_in,q1\n0.1,-0,2,0.0000001,0.30000000000000004\n"
    );
}

#[test]
fn pandas_style_optional_columns_are_read_unless_null() {
    let dir = tempfile::tempdir().unwrap();
    let ds = small(1);
    let mut cols = columns_of(&ds);
    let path = dir.path().join("opt.parquet");
    write_raw(&path, &SIM_COLUMNS, &cols, true);
    assert_eq!(bits(&read(&path).unwrap()), bits(&ds));
    cols[4][7] = None;
    write_raw(&path, &SIM_COLUMNS, &cols, true);
    let err = read(&path).unwrap_err();
    assert!(
        matches!(&err, DataError::Null { row: 7, column, .. } if column == "q2_in"),
        "{err}"
    );
    assert!(err.to_string().contains("opt.parquet"), "{err}");
}

#[test]
fn non_finite_values_are_reported_with_row_and_column() {
    let dir = tempfile::tempdir().unwrap();
    let ds = small(2);
    let mut cols = columns_of(&ds);
    cols[7][11] = Some(f64::NAN);
    let path = dir.path().join("nan.parquet");
    write_raw(&path, &SIM_COLUMNS, &cols, false);
    let err = read(&path).unwrap_err();
    let msg = err.to_string();
    assert!(
        matches!(&err, DataError::NonFinite { column, .. } if column == "q2"),
        "{msg}"
    );
    assert!(
        msg.contains("nan.parquet") && msg.contains("row 11") && msg.contains("NaN"),
        "{msg}"
    );

    let csv = dir.path().join("inf.csv");
    fs::write(&csv, "x,y,z,q1_in,q1\n1,2,3,4,5\n1,2,inf,4,5\n").unwrap();
    let err = read(&csv).unwrap_err();
    let msg = err.to_string();
    assert!(
        matches!(&err, DataError::NonFinite { column, .. } if column == "z"),
        "{msg}"
    );
    assert!(msg.contains("inf.csv") && msg.contains("line 3"), "{msg}");

    let err = Dataset::new(
        1,
        vec![0.0, 1.0, 2.0, 3.0, 4.0, 0.0, 0.0, 0.0, f64::NAN, 0.0],
    )
    .unwrap_err();
    assert!(
        matches!(&err, DataError::NonFiniteValue { row: 1, column, .. } if column == "q1_in"),
        "{err}"
    );
}

#[test]
fn wrong_columns_name_the_column() {
    let dir = tempfile::tempdir().unwrap();
    let ds = small(4);
    let cols = columns_of(&ds);
    let cases: Vec<(Vec<&str>, &str)> = vec![
        // Renamed, reordered, missing, extra.
        (
            vec![
                "x", "y", "z", "q1_in", "q2_in", "q3_in", "q1", "q2", "theta3",
            ],
            "theta3",
        ),
        (
            vec!["y", "x", "z", "q1_in", "q2_in", "q3_in", "q1", "q2", "q3"],
            "column 1 is `y`",
        ),
        (
            vec!["x", "y", "z", "q1_in", "q2_in", "q3_in", "q1", "q2"],
            "missing column `q3`",
        ),
        (
            vec![
                "x", "y", "z", "q1_in", "q2_in", "q3_in", "q1", "q2", "q3", "w",
            ],
            "unexpected column `w`",
        ),
    ];
    for (i, (names, want)) in cases.into_iter().enumerate() {
        let mut c = cols.clone();
        c.resize(names.len(), cols[0].clone());
        let path = dir.path().join(format!("cols{i}.parquet"));
        write_raw(&path, &names, &c, false);
        let err = read(&path).unwrap_err();
        let msg = err.to_string();
        assert!(matches!(err, DataError::Columns { .. }), "{msg}");
        assert!(
            msg.contains(want) && msg.contains(&format!("cols{i}.parquet")),
            "{msg}"
        );

        let csv = dir.path().join(format!("cols{i}.csv"));
        fs::write(&csv, format!("{}\n", names.join(","))).unwrap();
        let msg = read(&csv).unwrap_err().to_string();
        assert!(
            msg.contains(want) && msg.contains(&format!("cols{i}.csv")),
            "{msg}"
        );
    }

    // A non-DOUBLE column.
    let path = dir.path().join("int.parquet");
    let schema = parquet::schema::parser::parse_message_type(
        "message schema { REQUIRED DOUBLE x; REQUIRED DOUBLE y; REQUIRED DOUBLE z; \
         REQUIRED INT64 q1_in; REQUIRED DOUBLE q1; }",
    )
    .unwrap();
    let file = fs::File::create(&path).unwrap();
    let w = SerializedFileWriter::new(
        file,
        Arc::new(schema),
        Arc::new(WriterProperties::default()),
    )
    .unwrap();
    w.close().unwrap();
    let msg = read(&path).unwrap_err().to_string();
    assert!(msg.contains("`q1_in`") && msg.contains("INT64"), "{msg}");

    // An empty CSV has no header at all.
    let csv = dir.path().join("empty.csv");
    fs::write(&csv, "").unwrap();
    assert!(matches!(read(&csv).unwrap_err(), DataError::Columns { .. }));
}

#[test]
fn bad_csv_rows_name_line_and_column() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.csv");
    fs::write(&path, "x,y,z,q1_in,q1\n1,2,3,4,5\n1, 2 ,3,abc,5\n").unwrap();
    let err = read(&path).unwrap_err();
    assert!(
        matches!(&err, DataError::Parse { line: 3, column, value, .. } if column == "q1_in" && value == "abc"),
        "{err}"
    );
    fs::write(&path, "x,y,z,q1_in,q1\n1,2,3,4,5\n1,2,3,4\n").unwrap();
    let err = read(&path).unwrap_err();
    assert!(matches!(&err, DataError::Csv { line: 3, .. }), "{err}");
    assert!(err.to_string().contains("bad.csv"), "{err}");
    // Whitespace around values and a CRLF file are fine.
    fs::write(&path, "x, y,z,q1_in,q1\r\n1, 2,3,4, 5\r\n").unwrap();
    assert_eq!(read(&path).unwrap().values(), [1.0, 2.0, 3.0, 4.0, 5.0]);
}

#[test]
fn truncated_and_garbage_parquet_files_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("good.parquet");
    write(&small(5), &good).unwrap();
    let bytes = fs::read(&good).unwrap();
    let path = dir.path().join("bad.parquet");
    for len in [
        0,
        3,
        4,
        8,
        bytes.len() / 2,
        bytes.len() - 1,
        bytes.len() - 8,
    ] {
        fs::write(&path, &bytes[..len]).unwrap();
        let err = read(&path).unwrap_err();
        assert!(matches!(err, DataError::Corrupt { .. }), "len {len}: {err}");
        assert!(err.to_string().contains("bad.parquet"));
    }
    let garbage: Vec<u8> = (0..5000u32)
        .map(|i| (i.wrapping_mul(2654435761) >> 13) as u8)
        .collect();
    fs::write(&path, &garbage).unwrap();
    assert!(matches!(
        read(&path).unwrap_err(),
        DataError::Corrupt { .. }
    ));
    // Parquet framing around garbage.
    let mut framed = b"PAR1".to_vec();
    framed.extend(&garbage);
    framed.extend(100u32.to_le_bytes());
    framed.extend(b"PAR1");
    fs::write(&path, &framed).unwrap();
    assert!(matches!(
        read(&path).unwrap_err(),
        DataError::Corrupt { .. }
    ));
}

#[test]
fn no_single_byte_corruption_panics_or_passes_non_finite_values() {
    // Flip every byte of a small file in turn: read may fail or (for bytes
    // inside the value data, which Parquet does not checksum) succeed with
    // changed values, but it must return, never panic, and whatever it
    // returns is a valid dataset.
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("good.parquet");
    let ds = small(6);
    write(&ds, &good).unwrap();
    let bytes = fs::read(&good).unwrap();
    let path = dir.path().join("flip.parquet");
    fs::write(&path, &bytes).unwrap();
    // One open handle and one-byte writes: creating thousands of files is
    // slow on some file systems.
    let mut file = fs::OpenOptions::new().write(true).open(&path).unwrap();
    let mut put = |at: usize, byte: u8| {
        file.seek(SeekFrom::Start(at as u64)).unwrap();
        file.write_all(&[byte]).unwrap();
    };
    let mut errors = 0;
    for (i, &orig) in bytes.iter().enumerate() {
        put(i, orig ^ 0xA5);
        match std::panic::catch_unwind(|| read(&path)) {
            Ok(Ok(d)) if bits(&d) == bits(&ds) => {}
            Ok(Err(_)) => errors += 1,
            Ok(Ok(d)) => assert!(d.values().iter().all(|v| v.is_finite())),
            Err(_) => panic!("read panicked with byte {i} flipped"),
        }
        put(i, orig);
    }
    assert!(
        errors > bytes.len() / 10,
        "{errors} errors of {}",
        bytes.len()
    );
}

#[test]
fn unwritable_paths_give_file_errors_and_leave_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let ds = small(7);
    let missing = dir.path().join("no/such/dir/d.parquet");
    let err = write(&ds, &missing).unwrap_err();
    assert!(
        matches!(&err, DataError::Fs(f) if f.kind() == std::io::ErrorKind::NotFound),
        "{err:?}"
    );
    assert!(err.to_string().contains("no/such/dir/d.parquet"), "{err}");

    // A directory at the target is refused, naming it and what it is: no
    // temporary file is left and the directory is untouched.
    let target = dir.path().join("taken.csv");
    fs::create_dir(&target).unwrap();
    let err = write(&ds, &target).unwrap_err();
    assert!(
        matches!(err, DataError::Fs(nik_fs::FsError::NotRegular { .. })),
        "{err:?}"
    );
    assert!(err.to_string().contains("taken.csv") && err.to_string().contains("a directory"));
    let entries: Vec<_> = fs::read_dir(dir.path()).unwrap().collect();
    assert_eq!(entries.len(), 1, "{entries:?}");
    assert!(target.is_dir());

    let err = write(&ds, &dir.path().join("d.txt")).unwrap_err();
    assert!(matches!(err, DataError::Format { .. }), "{err}");
    assert!(matches!(
        read(&dir.path().join("d")).unwrap_err(),
        DataError::Format { .. }
    ));
    let err = read(&dir.path().join("absent.parquet")).unwrap_err();
    assert!(matches!(err, DataError::Io { .. }) && err.to_string().contains("absent.parquet"));
}

#[test]
fn rewriting_replaces_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("d.parquet");
    write(&small(8), &path).unwrap();
    let second = awkward();
    write(&second, &path).unwrap();
    assert_eq!(bits(&read(&path).unwrap()), bits(&second));
}

#[test]
fn dataset_new_checks_shape() {
    assert!(matches!(
        Dataset::new(0, vec![]),
        Err(DataError::Shape { .. })
    ));
    let err = Dataset::new(3, vec![0.0; 10]).unwrap_err();
    assert!(err.to_string().contains("10 values"), "{err}");
    let ds = Dataset::new(3, vec![0.0; 18]).unwrap();
    assert_eq!((ds.rows(), ds.width(), ds.dof()), (2, 9, 3));
}

fn fixture(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

#[test]
fn golden_files_from_this_crate_pandas_and_polars() {
    // sim_grid3_seed11.csv was written by this crate; the Parquet files by
    // pandas 3.1 / pyarrow 26 (OPTIONAL columns, SNAPPY) and polars 2.2
    // (ZSTD) from that CSV.
    let cfg = DatasetConfig {
        sampling: Sampling::Grid {
            points_per_joint: 3,
            samples: 1,
        },
        eps: 0.2,
        seed: 11,
    };
    let ds = generate(&preset("sim").unwrap(), &cfg).unwrap();
    // Also pins the generator: the same seed gives the same bits in every
    // version of nik.
    assert_eq!(
        bits(&read(&fixture("sim_grid3_seed11.csv")).unwrap()),
        bits(&ds)
    );
    assert_eq!(
        bits(&read(&fixture("pandas_snappy.parquet")).unwrap()),
        bits(&ds)
    );
    let err = read(&fixture("polars_zstd.parquet")).unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, DataError::Unsupported { .. }), "{msg}");
    assert!(
        msg.contains("ZSTD") && msg.contains("snappy") && msg.contains("polars_zstd"),
        "{msg}"
    );
}
