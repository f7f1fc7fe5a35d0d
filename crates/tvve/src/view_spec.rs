//! Parsing `--views` and `--bounds`: `cube`, `lookat:th,ph,r,thu,phu[;...]` (degrees), and
//! `rlbench | fit | x0,y0,z0,x1,y1,z1`.

use anyhow::{Context, Result, bail};
use tvve_geom::{Camera, CubeView, LookAtParams, PointCloud, Projection, SceneBounds, World};

/// One requested view: a name for files and its camera.
pub struct NamedView {
    pub name: String,
    pub camera: Camera,
}

/// Cameras for a `--views` value.
pub fn parse_views(spec: &str, projection: Projection, size: usize) -> Result<Vec<NamedView>> {
    let spec = spec.trim();
    if spec == "cube" {
        return CubeView::ALL
            .iter()
            .map(|v| {
                Ok(NamedView {
                    name: v.name().to_string(),
                    camera: v.camera(size)?,
                })
            })
            .collect();
    }
    let Some(list) = spec.strip_prefix("lookat:") else {
        bail!("--views {spec:?}: expected `cube` or `lookat:THETA,PHI,R,THETA_UP,PHI_UP[;...]`");
    };
    list.split(';')
        .filter(|s| !s.trim().is_empty())
        .enumerate()
        .map(|(i, one)| {
            let params =
                parse_lookat(one).with_context(|| format!("--views look-at view {i} ({one:?})"))?;
            let camera = params
                .camera(projection, size)
                .with_context(|| format!("--views look-at view {i} ({one:?})"))?;
            Ok(NamedView {
                name: format!("lookat{i}"),
                camera,
            })
        })
        .collect()
}

fn parse_lookat(s: &str) -> Result<LookAtParams> {
    let v: Vec<f64> = s
        .split(',')
        .map(|t| {
            t.trim()
                .parse::<f64>()
                .with_context(|| format!("{t:?} is not a number"))
        })
        .collect::<Result<_>>()?;
    let [theta, phi, r, theta_up, phi_up] = v[..] else {
        bail!(
            "expected 5 numbers (theta, phi, r, theta_up, phi_up), got {}",
            v.len()
        );
    };
    Ok(LookAtParams {
        theta: theta.to_radians(),
        phi: phi.to_radians(),
        r,
        theta_up: theta_up.to_radians(),
        phi_up: phi_up.to_radians(),
    })
}

/// Scene bounds for a `--bounds` value (`fit` uses the cloud's finite bounding box).
pub fn parse_bounds(spec: &str, cloud: &PointCloud<World>) -> Result<SceneBounds> {
    match spec.trim() {
        "rlbench" => Ok(SceneBounds::RLBENCH),
        "fit" => {
            let mut lo = [f64::INFINITY; 3];
            let mut hi = [f64::NEG_INFINITY; 3];
            for p in cloud
                .xyz()
                .iter()
                .filter(|p| p.iter().all(|v| v.is_finite()))
            {
                for a in 0..3 {
                    lo[a] = lo[a].min(p[a] as f64);
                    hi[a] = hi[a].max(p[a] as f64);
                }
            }
            // Pad degenerate (flat) axes so the bounds stay valid.
            for a in 0..3 {
                if hi[a] - lo[a] < 1e-6 {
                    lo[a] -= 0.5e-3;
                    hi[a] += 0.5e-3;
                }
            }
            SceneBounds::new(lo, hi).context("--bounds fit: the cloud has no finite points")
        }
        other => {
            let v: Vec<f64> = other
                .split(',')
                .map(|t| {
                    t.trim()
                        .parse::<f64>()
                        .with_context(|| format!("--bounds: {t:?} is not a number"))
                })
                .collect::<Result<_>>()?;
            let Ok(flat) = <[f64; 6]>::try_from(v.as_slice()) else {
                bail!(
                    "--bounds {other:?}: expected `rlbench`, `fit` or 6 numbers x0,y0,z0,x1,y1,z1"
                );
            };
            SceneBounds::from_flat(flat).with_context(|| format!("--bounds {other:?}"))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_views_and_names_bad_values() {
        let ortho = Projection::Orthographic { half_width: 1.0 };
        assert_eq!(parse_views("cube", ortho, 32).unwrap().len(), 3);
        let v = parse_views("lookat:60,30,1.2,0,0;90,0,1,0,0", ortho, 32).unwrap();
        assert_eq!(v.len(), 2);
        assert!((v[0].camera.eye().norm() - 1.2).abs() < 1e-12);
        let err = format!(
            "{:#}",
            parse_views("lookat:60,30,0,0,0", ortho, 32).err().unwrap()
        );
        assert!(err.contains("look-at r") && err.contains("view 0"), "{err}");
        let err = format!(
            "{:#}",
            parse_views("lookat:60,x,1,0,0", ortho, 32).err().unwrap()
        );
        assert!(err.contains("\"x\""), "{err}");
        assert!(parse_views("lookat:1,2,3", ortho, 32).is_err());
        assert!(parse_views("top", ortho, 32).is_err());
    }

    #[test]
    fn parses_bounds() {
        let c = PointCloud::<World>::new(vec![[0.0, 0.0, 0.0], [1.0, 2.0, 0.0]], vec![[0.0; 3]; 2])
            .unwrap();
        assert_eq!(parse_bounds("rlbench", &c).unwrap(), SceneBounds::RLBENCH);
        let fit = parse_bounds("fit", &c).unwrap();
        assert_eq!(fit.max()[1], 2.0);
        assert!(fit.max()[2] > fit.min()[2]);
        assert!(parse_bounds("0,0,0,1,1", &c).is_err());
        let err = format!("{:#}", parse_bounds("0,0,0,1,-1,1", &c).err().unwrap());
        assert!(err.contains("axis 1"), "{err}");
    }
}
