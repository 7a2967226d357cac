//! The run list: sizes, order, keys and seeds, spec validation and shards.

use super::*;

#[test]
fn run_list_size_order_keys_and_seeds() {
    let spec = SearchSpec::default_grid("sim");
    let runs = spec.runs();
    assert_eq!(runs.len(), 4 * 4 * 4 * 10);
    let (o, a, l) = (4, 4, 4);
    for (i, r) in runs.iter().enumerate() {
        assert_eq!(r.index, i);
        let oi = spec
            .optimizers
            .iter()
            .position(|x| *x == r.optimizer)
            .unwrap();
        let ai = spec
            .activations
            .iter()
            .position(|x| *x == r.activation)
            .unwrap();
        let li = spec.losses.iter().position(|x| *x == r.loss).unwrap();
        assert_eq!(
            i,
            ((r.repeat * o + oi) * a + ai) * l + li,
            "documented order"
        );
        assert_eq!(r.seed, run_seed(spec.base_seed, r.repeat));
    }
    assert_eq!(runs[0].key(), "sgd/relu/mse/r0");
    assert_eq!(runs[63].key(), "nadam/sigmoid/log_cosh/r0");
    let r = runs
        .iter()
        .find(|r| {
            r.optimizer == "adam" && r.activation == "swish" && r.loss == "mse" && r.repeat == 3
        })
        .unwrap();
    assert_eq!(r.key(), "adam/swish/mse/r3");
    let unique: HashSet<String> = runs.iter().map(RunSpec::key).collect();
    assert_eq!(unique.len(), runs.len());
    // One seed per repeat, the same for every configuration, distinct repeats.
    let seeds: BTreeSet<(usize, u64)> = runs.iter().map(|r| (r.repeat, r.seed)).collect();
    assert_eq!(seeds.len(), 10);
    assert_eq!(seeds.iter().map(|s| s.1).collect::<HashSet<_>>().len(), 10);
}

#[test]
fn seeds_are_splitmix64_outputs() {
    // Published SplitMix64 outputs for seed 0 (the xoshiro reference code).
    assert_eq!(run_seed(0, 0), 0xE220_A839_7B1D_CDAF);
    assert_eq!(run_seed(0, 1), 0x6E78_9E6A_A1B9_65F4);
    assert_eq!(run_seed(0, 2), 0x06C4_5D18_8009_454F);
    assert_ne!(run_seed(1, 0), run_seed(0, 0));
}

#[test]
fn spec_validation_names_the_field() {
    let mut s = small_spec();
    s.losses.push("mse".into());
    assert!(matches!(s.validate(), Err(SearchError::Spec { field, .. }) if field == "losses"));
    let mut s = small_spec();
    s.optimizers.clear();
    assert!(matches!(s.validate(), Err(SearchError::Spec { field, .. }) if field == "optimizers"));
    let mut s = small_spec();
    s.activations[0] = "re lu".into();
    assert!(matches!(s.validate(), Err(SearchError::Spec { field, .. }) if field == "activations"));
    let mut s = small_spec();
    s.repeats = 0;
    assert!(matches!(s.validate(), Err(SearchError::Spec { field, .. }) if field == "repeats"));
    assert!(small_spec().validate().is_ok());
}

#[test]
fn shards_partition_the_runs() {
    let runs = small_spec().runs();
    for n in [1, 2, 3, 4, 5, 7, 36, 50] {
        let mut all = Vec::new();
        let mut sizes = Vec::new();
        for i in 0..n {
            let s = shard(&runs, i, n).unwrap();
            // Order preserved within a shard.
            assert!(s.windows(2).all(|w| w[0].index < w[1].index));
            sizes.push(s.len());
            all.extend(s.into_iter().map(|r| r.index));
        }
        let distinct: HashSet<usize> = all.iter().copied().collect();
        assert_eq!(all.len(), runs.len(), "n = {n}: disjoint");
        assert_eq!(
            distinct,
            (0..runs.len()).collect(),
            "n = {n}: union is everything"
        );
        assert!(
            sizes.iter().max().unwrap() - sizes.iter().min().unwrap() <= 1,
            "n = {n}: balanced {sizes:?}"
        );
    }
    assert!(shard(&runs, 3, 3).is_err());
    assert!(shard(&runs, 0, 0).is_err());
}

#[test]
fn shard_text_parses_zero_based() {
    assert_eq!(parse_shard("2/4").unwrap(), (2, 4));
    assert_eq!(parse_shard("0/1").unwrap(), (0, 1));
    assert_eq!(parse_shard(" 3 / 4 ").unwrap(), (3, 4));
    for bad in ["4/4", "0/0", "a/4", "2", "-1/3", "1/-3", "", "1/2/3"] {
        let e = parse_shard(bad).unwrap_err();
        assert!(
            matches!(&e, SearchError::Shard { text, .. } if text == bad),
            "{bad:?}: {e}"
        );
    }
    let msg = parse_shard("4/4").unwrap_err().to_string();
    assert!(msg.contains("0-based") && msg.contains("4/4"), "{msg}");
}
