//! `gaitlab robot inspect <dir> [--q ...] [--json]`: masses, frames, foot positions and
//! Jacobians at a configuration, for people and for external cross-checks.

use std::io::Write;
use std::path::Path;

use super::CliError;
use crate::robot::{configuration_from_values, inspect, RobotDescription};

/// Runs `robot inspect`.
pub fn inspect_robot(
    dir: &Path,
    q: Option<&str>,
    json: bool,
    out: &mut dyn Write,
) -> Result<(), CliError> {
    let desc = RobotDescription::load(dir)?;
    let q = match q {
        None => desc.nominal_q(),
        Some(text) => {
            let values = text
                .split(',')
                .map(|s| {
                    s.trim().parse::<f64>().map_err(|_| {
                        CliError::Input(format!(
                            "--q: `{s}` is not a number (expected comma-separated values)"
                        ))
                    })
                })
                .collect::<Result<Vec<f64>, _>>()?;
            configuration_from_values(&desc, &values)?
        }
    };
    let report = inspect(&desc, &q)?;
    if json {
        writeln!(
            out,
            "{}",
            serde_json::to_string_pretty(&report).map_err(|e| CliError::Input(e.to_string()))?
        )?;
        return Ok(());
    }
    writeln!(out, "robot {} ({})", desc.name, desc.urdf_path.display())?;
    writeln!(out, "  total mass   {:.4} kg", desc.model.total_mass())?;
    writeln!(
        out,
        "  nq / nv      {} / {}",
        desc.model.nq(),
        desc.model.nv()
    )?;
    writeln!(
        out,
        "  joints       {}",
        desc.model.joint_names().join(", ")
    )?;
    let mut data = desc.model.new_data();
    crate::robot::forward_kinematics(&desc.model, &mut data, &q);
    for (name, f) in desc.feet.iter().zip(&desc.foot_frames) {
        let p = data.frame_position(*f);
        writeln!(
            out,
            "  foot {:<8} at ({:+.4}, {:+.4}, {:+.4}) m",
            name, p.x, p.y, p.z
        )?;
    }
    let com = crate::robot::center_of_mass(&desc.model, &mut data, &q);
    writeln!(
        out,
        "  centre of mass ({:+.4}, {:+.4}, {:+.4}) m",
        com.x, com.y, com.z
    )?;
    writeln!(out, "  (--json for frames, Jacobians and inertias)")?;
    Ok(())
}
