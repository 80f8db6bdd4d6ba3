//! One perturbation of a mismatch sample at a time: runs a scheme on
//! sample `S` of `experiments/mismatch.toml` with only one part of its plant
//! kept (`noise`, `mass`, `inertia`, `com`, `thrust`, or `all`), on the lag
//! plant or with ideal rotors, at one amplitude, and prints the verdict and
//! the tilt, the arm joints and the EE position at nine instants. The
//! diagnostic behind the book's reading of the mismatch study.
//!
//! ```sh
//! cargo run --release -p aphri-experiments --example mismatch_parts -- 1 joint-space noise lag 0
//! ```

use std::path::Path;
use std::process::ExitCode;

use aphri_experiments::Study;
use aphri_experiments::studies::mismatch::MismatchStudy;
use aphri_experiments::studies::table1::run::run;
use aphri_sim::mismatch::MismatchSettings;
use aphri_sim::noise::NoiseSettings;

/// How to call it.
const USAGE: &str = "usage: mismatch_parts SAMPLE SCHEME (all|noise|mass|inertia|com|thrust) (lag|ideal) AMPLITUDE_N";

fn main() -> ExitCode {
    match diagnose(&std::env::args().skip(1).collect::<Vec<_>>()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("mismatch_parts: {e}");
            ExitCode::FAILURE
        }
    }
}

fn diagnose(args: &[String]) -> Result<(), String> {
    let [sample, scheme, part, rotors, amplitude] = args else {
        return Err(USAGE.into());
    };
    let sample: usize = sample.parse().map_err(|_| USAGE.to_owned())?;
    let amplitude: f64 = amplitude.parse().map_err(|_| USAGE.to_owned())?;
    let study = MismatchStudy::load(Path::new("experiments/mismatch.toml"), false)
        .map_err(|e| e.to_string())?;
    let k = study
        .columns
        .iter()
        .position(|c| c.base_scheme == *scheme)
        .ok_or_else(|| format!("{scheme:?} is not a scheme of the study"))?;
    if sample >= study.samples.len() {
        return Err(format!(
            "sample {sample}: the study has {}",
            study.samples.len()
        ));
    }
    let mut column = study.column(sample, k);
    let plant = &mut column.scenario.spec.plant;
    plant.rotors.lag = match rotors.as_str() {
        "lag" => true,
        "ideal" => false,
        _ => return Err(USAGE.into()),
    };
    let m = &mut plant.mismatch;
    let keep_links = |m: &mut MismatchSettings, mass: bool, inertia: bool, com: bool| {
        m.thrust_coefficient_scale = 1.0;
        for l in &mut m.links {
            if !mass {
                l.mass_scale = 1.0;
            }
            if !inertia {
                l.inertia_scale = 1.0;
            }
            if !com {
                l.com_shift = [0.0; 3];
            }
        }
    };
    match part.as_str() {
        "all" => {}
        "noise" => *m = MismatchSettings::default(),
        "mass" => keep_links(m, true, false, false),
        "inertia" => keep_links(m, false, true, false),
        "com" => keep_links(m, false, false, true),
        "thrust" => {
            let t = m.thrust_coefficient_scale;
            *m = MismatchSettings::default();
            m.thrust_coefficient_scale = t;
        }
        _ => return Err(USAGE.into()),
    }
    if part != "all" && part != "noise" {
        plant.noise = NoiseSettings::default();
    }
    let (row, recording) =
        run(&column, &study.plan.pulses, amplitude, &study.criteria).map_err(|e| e.to_string())?;
    println!(
        "sample {sample}, {scheme}, {part} only, {rotors} rotors, {amplitude} N: stable {}, t = {} s, final EE error {:?} m {}",
        row.stable, row.time_s, row.final_position_error_m, row.reason
    );
    let col = |name: &str| {
        recording
            .column_index(name)
            .ok_or_else(|| format!("no column {name}"))
    };
    let cols = [
        "t[s]",
        "tilt[deg]",
        "q_a_1[rad]",
        "q_a_2[rad]",
        "q_a_3[rad]",
        "ee_x[m]",
        "ee_y[m]",
        "ee_z[m]",
    ]
    .map(col);
    let cols = cols.into_iter().collect::<Result<Vec<_>, _>>()?;
    println!("t[s] tilt[deg] q_a_1[rad] q_a_2[rad] q_a_3[rad] ee_x[m] ee_y[m] ee_z[m]");
    let n = recording.len();
    for i in (0..8).map(|j| j * (n - 1) / 8).chain([n - 1]) {
        let r = recording.row(i);
        let line: Vec<String> = cols.iter().map(|&c| format!("{:.4}", r[c])).collect();
        println!("{}", line.join(" "));
    }
    Ok(())
}
