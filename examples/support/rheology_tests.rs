//! Tests of the `rheology` driver: flags, ranges, species, presets, JSON.
use super::*;
use clap::Parser;
use granular_rheology::Preset;
use granular_rheology::point::MethodSettings;

fn cli(args: &[&str]) -> Cli {
    Cli::try_parse_from(std::iter::once("rheology").chain(args.iter().copied()))
        .expect("valid flags")
}
fn refused(args: &[&str]) -> String {
    Cli::try_parse_from(std::iter::once("rheology").chain(args.iter().copied()))
        .expect_err("must be refused")
        .to_string()
}

#[test]
fn the_flags_are_consistent() {
    Cli::command().debug_assert();
}

#[test]
fn bad_values_name_the_flag_and_its_range() {
    for (args, flag, range) in [
        (&["--x1", "1.5"][..], "--x1", "(0, 1]"),
        (&["--x1", "0"], "--x1", "(0, 1]"),
        (&["--particles", "-5"], "--particles", "[1, 1e15]"),
        (&["--particles", "0"], "--particles", "[1, 1e15]"),
        (&["--particles", "2.5"], "--particles", "whole number"),
        (&["--shear-rate", "-5"], "--shear-rate", "[0, inf)"),
        (&["--alpha", "1.1"], "--alpha", "[0, 1]"),
        (&["--phi", "x"], "--phi", "not a number"),
        (&["--beta12", "2"], "--beta12", "[-1, 1]"),
        (&["--inertia", "0.7"], "--inertia", "(0, 2/3]"),
        (&["--windows", "1"], "--windows", "[2, 1e15]"),
        (&["--dim", "4"], "--dim", "2..=3"),
        (&["--species", "1:1"], "--species", "MASS:DIAMETER:FRACTION"),
        (&["--alpha-pair", "1:2"], "--alpha-pair", "I:J:VALUE"),
    ] {
        let message = refused(args);
        assert!(
            message.contains(flag) && message.contains(range),
            "{args:?}: {message}"
        );
    }
    assert!(refused(&["--species", "1:1:1", "--mass-ratio", "2"]).contains("cannot be used"));
    assert!(refused(&["--bogus"]).contains("--bogus"));
}

#[test]
fn each_method_takes_its_own_preset_and_flags_override_it() {
    let md = cli(&["--method", "md"]).request().unwrap();
    let MethodSettings::Md(s) = &md.method else {
        panic!()
    };
    assert_eq!(s.config.particles, Preset::Standard.md_config().particles);
    let md = cli(&["--method", "md", "--particles", "5e2", "--windows", "8"])
        .request()
        .unwrap();
    let MethodSettings::Md(s) = &md.method else {
        panic!()
    };
    assert_eq!((s.config.particles, s.run.windows), (500, 8));
    assert!(
        cli(&["--method", "md", "--boltzmann"])
            .request()
            .unwrap_err()
            .starts_with("--boltzmann")
    );
}

#[test]
fn species_come_from_flags_files_or_the_binary_shorthand() {
    let flags = cli(&[
        "--species",
        "1:1:0.5",
        "--species",
        "0.25:1:0.5",
        "--alpha-pair",
        "1:2:0.8",
    ]);
    let from_flags = flags.point_spec().unwrap();
    let binary = cli(&["--alpha12", "0.8"]).point_spec().unwrap();
    assert_eq!(
        from_flags.mixture.mixture::<2>().unwrap(),
        binary.mixture.mixture::<2>().unwrap()
    );
    let path = std::env::temp_dir().join(format!("rheology-mixture-{}.toml", std::process::id()));
    std::fs::write(
        &path,
        "alpha = 0.9\npacking_fraction = 0.2\nalpha_pairs = [{ i = 1, j = 2, value = 0.8 }]\n\
         species = [{ mass = 1, diameter = 1, fraction = 0.5 }, { mass = 0.25, diameter = 1, fraction = 0.5 }]\n",
    )
    .unwrap();
    let file = cli(&["--mixture", path.to_str().unwrap()])
        .point_spec()
        .unwrap();
    assert_eq!(file.mixture, from_flags.mixture);
    std::fs::write(&path, "alpha = 0.9\nphi = 0.2\n").unwrap();
    let bad = cli(&["--mixture", path.to_str().unwrap()])
        .point_spec()
        .unwrap_err();
    assert!(bad.starts_with("--mixture:"), "{bad}");
    std::fs::remove_file(&path).unwrap();
    assert_eq!(
        cli(&["--x1", "1"])
            .point_spec()
            .unwrap()
            .mixture
            .species
            .len(),
        1
    );
}

#[test]
fn rough_flags_select_the_rough_rule() {
    assert!(cli(&[]).point_spec().unwrap().rough.is_none());
    let rough = cli(&["--beta", "0.1", "--beta12", "0.2"])
        .point_spec()
        .unwrap()
        .rough
        .unwrap();
    assert_eq!(rough.beta_matrix(2), vec![vec![0.1, 0.2], vec![0.2, 0.1]]);
    assert!(
        cli(&["--inertia", "0.3"])
            .point_spec()
            .unwrap()
            .rough
            .is_some()
    );
}

#[test]
fn flags_a_method_does_not_use_are_named() {
    let named = |args: &[&str], given: &[&str]| -> Vec<String> {
        let given: Vec<String> = given.iter().map(|g| g.to_string()).collect();
        cli(args)
            .ignored(&given)
            .into_iter()
            .map(|w| w.message)
            .collect()
    };
    assert!(named(&["--dt", "0.02"], &["dt"])[0].starts_with("--dt applies to --scheme stepped"));
    assert!(
        named(&["--method", "md", "--epoch", "2"], &["method", "epoch"])[0]
            .starts_with("--epoch applies to esmc only")
    );
    assert!(
        named(&["--method", "grad", "--seed", "3"], &["method", "seed"])[0].starts_with("--seed")
    );
    assert!(named(&["--method", "md", "--tc", "1e-4"], &["method", "tc"]).is_empty());
    assert!(
        named(
            &["--method", "md", "--replicas", "2"],
            &["method", "replicas"]
        )
        .is_empty()
    );
    let MethodSettings::Md(md) = cli(&["--method", "md", "--replicas", "2"])
        .request()
        .unwrap()
        .method
    else {
        panic!("an MD request")
    };
    assert_eq!(md.config.replicas, 2);
    assert!(
        named(&["--closure", "sonine"], &["closure"])[0]
            .starts_with("--closure applies to the theories")
    );
    assert!(
        named(
            &["--method", "enskog-grad", "--closure", "maxwellian"],
            &["method", "closure"]
        )
        .is_empty()
    );
}

#[test]
fn the_closure_reaches_the_theory_and_sonine_is_refused_under_grad_shear() {
    let run = |args: &[&str]| run_point(&cli(args).request().unwrap(), &PointControl::default());
    let cooling = |closure: &str| {
        run(&[
            "--method",
            "navier-stokes",
            "--shear-rate",
            "0",
            "--closure",
            closure,
        ])
        .unwrap()
        .rheology
    };
    // The two closures give different cooling states, each its library branch.
    let (maxwellian, sonine) = (cooling("maxwellian"), cooling("sonine"));
    assert!(maxwellian.kurtosis.iter().all(Option::is_none));
    assert!(sonine.kurtosis.iter().all(Option::is_some));
    assert_ne!(
        maxwellian.temperature_ratio.mean,
        sonine.temperature_ratio.mean
    );
    let e = run(&["--method", "enskog-grad", "--closure", "sonine"]).unwrap_err();
    assert!(e.to_string().contains("--closure maxwellian"), "{e}");
}

#[test]
fn json_echoes_the_inputs_and_carries_the_warnings() {
    // A single short ESMC run: few effective samples, so a warning to carry.
    let c = cli(&[
        "--method",
        "esmc",
        "--replicas",
        "1",
        "--particles",
        "300",
        "--warmup",
        "30",
        "--collisions-per-particle",
        "10",
        "--windows",
        "3",
        "--alpha",
        "0.7",
    ]);
    let report = run_point(&c.request().unwrap(), &PointControl::default()).unwrap();
    let v: serde_json::Value = serde_json::from_str(&output::json(&report)).unwrap();
    assert_eq!(v["inputs"]["point"]["mixture"]["alpha"], 0.7);
    assert_eq!(v["inputs"]["settings"]["config"]["particles"], 300);
    assert_eq!(v["inputs"]["settings"]["config"]["replicas"], 1);
    assert_eq!(v["inputs"]["method"], "esmc");
    assert_eq!(v["mole_fractions"], serde_json::json!([0.5, 0.5]));
    assert_eq!(v["t_fractions"].as_array().unwrap().len(), 2);
    assert!(v["t1_t2"]["mean"].is_number());
    let codes: Vec<&str> = v["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w["code"].as_str().unwrap())
        .collect();
    assert!(codes.contains(&"few_samples"), "{codes:?}");
    assert_eq!(v["stopped"], false);
}

#[test]
fn library_errors_point_at_the_flags() {
    let run = |args: &[&str]| run_point(&cli(args).request().unwrap(), &PointControl::default());
    let e = run(&["--dim", "3", "--phi", "0.7", "--method", "grad"]).unwrap_err();
    assert_eq!(
        cli::flags_of(&e),
        Some("--phi (or packing_fraction of --mixture)"),
        "{e}"
    );
    let e = run(&[
        "--species",
        "1:1:0.5",
        "--species",
        "1:1:0.6",
        "--method",
        "grad",
    ])
    .unwrap_err();
    assert_eq!(cli::flags_of(&e), Some("--x1 or --species"), "{e}");
    let e = run(&["--alpha-pair", "1:3:0.5", "--method", "grad"]).unwrap_err();
    assert_eq!(cli::flags_of(&e), Some("--alpha-pair"), "{e}");
    let e = run(&["--method", "md", "--particles", "1e12"]).unwrap_err();
    assert_eq!(cli::flags_of(&e), Some("--particles"), "{e}");
}
