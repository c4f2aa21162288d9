//! Faults a simulated robot can be given ([`Fault`]) and their command-line spelling
//! ([`parse_faults`]): a robot dies, stalls or goes silent at a server time.

/// A fault to inject into one robot, at a server time.
#[derive(Clone, Debug, PartialEq)]
pub enum Fault {
    /// The robot stops for good at `at` (it keeps what it holds).
    Dead {
        /// Robot id.
        robot: String,
        /// Server time.
        at: f64,
    },
    /// The robot stops moving at `at` for `secs`, still reporting.
    Stall {
        /// Robot id.
        robot: String,
        /// Server time.
        at: f64,
        /// Server seconds.
        secs: f64,
    },
    /// The robot neither moves nor reports from `at` for `secs`.
    Silent {
        /// Robot id.
        robot: String,
        /// Server time.
        at: f64,
        /// Server seconds.
        secs: f64,
    },
}

impl Fault {
    pub(crate) fn robot(&self) -> &str {
        match self {
            Fault::Dead { robot, .. }
            | Fault::Stall { robot, .. }
            | Fault::Silent { robot, .. } => robot,
        }
    }
}

/// Parses `dead:ROBOT@T`, `stall:ROBOT@T+SECS`, `silent:ROBOT@T+SECS`, comma-separated (times in
/// server seconds).
///
/// # Errors
/// The entry that could not be read, and why.
pub fn parse_faults(spec: &str) -> Result<Vec<Fault>, String> {
    let mut out = Vec::new();
    for part in spec.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        let (kind, rest) = part
            .split_once(':')
            .ok_or_else(|| format!("{part:?}: expected KIND:ROBOT@TIME"))?;
        let (robot, when) = rest
            .rsplit_once('@')
            .ok_or_else(|| format!("{part:?}: expected ROBOT@TIME"))?;
        let num = |s: &str| -> Result<f64, String> {
            s.trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite() && *v >= 0.0)
                .ok_or_else(|| format!("{part:?}: {s:?} is not a time ≥ 0"))
        };
        let robot = robot.to_string();
        let f = match kind {
            "dead" => Fault::Dead {
                robot,
                at: num(when)?,
            },
            "stall" | "silent" => {
                let (at, secs) = when
                    .split_once('+')
                    .ok_or_else(|| format!("{part:?}: expected ROBOT@TIME+SECONDS"))?;
                let (at, secs) = (num(at)?, num(secs)?);
                if kind == "stall" {
                    Fault::Stall { robot, at, secs }
                } else {
                    Fault::Silent { robot, at, secs }
                }
            }
            other => {
                return Err(format!(
                    "{part:?}: unknown fault {other:?} (dead, stall, silent)"
                ))
            }
        };
        out.push(f);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn faults_parse() {
        let f = parse_faults("dead:bot-2@120, stall:bot-1@60+30,silent:r@5+200").unwrap();
        assert_eq!(
            f,
            vec![
                Fault::Dead {
                    robot: "bot-2".into(),
                    at: 120.0
                },
                Fault::Stall {
                    robot: "bot-1".into(),
                    at: 60.0,
                    secs: 30.0
                },
                Fault::Silent {
                    robot: "r".into(),
                    at: 5.0,
                    secs: 200.0
                },
            ]
        );
        assert!(parse_faults("explode:r@1").is_err());
        assert!(parse_faults("stall:r@1").is_err());
        assert!(parse_faults("dead:r@-1").is_err());
        assert!(parse_faults("").unwrap().is_empty());
    }
}
