//! Appearance: procedural materials, a colour evaluated at a WORLD point (so a table's checker or
//! a wall's stripes stay put whatever moves), with solid, checker, stripe and seeded value-noise
//! textures; and the [`Lighting`] (Lambert + ambient) that shades them.

/// How a material mixes its two colours over space.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Texture {
    /// The base colour everywhere.
    Solid,
    /// A 3D checkerboard of cubes of side `size` metres, alternating base and alt; the cube with
    /// its corner at the world origin is base. A non-positive or non-finite size gives base.
    Checker {
        /// Cube side, metres.
        size: f32,
    },
    /// Slabs of `width` metres across world axis `axis` (0 = x, 1 = y, 2 = z; larger values are
    /// read as 2), alternating base and alt; the slab starting at 0 is base. A non-positive or
    /// non-finite width gives base.
    Stripes {
        /// Slab width, metres.
        width: f32,
        /// World axis the stripes run across.
        axis: usize,
    },
    /// Smooth value noise with features about `scale` metres across, mixing base (0) and alt (1);
    /// the same seed gives the same pattern everywhere. A non-positive or non-finite scale gives
    /// base.
    Noise {
        /// Feature size, metres.
        scale: f32,
        /// Pattern seed.
        seed: u64,
    },
}

/// A surface's colour (linear RGB in `[0, 1]`), before lighting.
#[derive(Debug, Clone, PartialEq)]
pub struct Material {
    /// The primary colour.
    pub base: [f32; 3],
    /// The secondary colour of checker, stripes and noise.
    pub alt: [f32; 3],
    /// The pattern mixing them.
    pub texture: Texture,
}

impl Material {
    /// A single-colour material.
    pub fn solid(base: [f32; 3]) -> Self {
        Material {
            base,
            alt: base,
            texture: Texture::Solid,
        }
    }

    /// The colour at `world` (metres).
    pub fn colour_at(&self, world: [f32; 3]) -> [f32; 3] {
        let t = match self.texture {
            Texture::Solid => return self.base,
            Texture::Checker { size } => {
                if !(size > 0.0 && size.is_finite()) {
                    return self.base;
                }
                let parity = world
                    .iter()
                    .fold(0i64, |a, &c| a.wrapping_add(floor_i64(c / size)));
                return self.pick(parity);
            }
            Texture::Stripes { width, axis } => {
                if !(width > 0.0 && width.is_finite()) {
                    return self.base;
                }
                return self.pick(floor_i64(world[axis.min(2)] / width));
            }
            Texture::Noise { scale, seed } => {
                if !(scale > 0.0 && scale.is_finite()) {
                    return self.base;
                }
                value_noise(world.map(|c| c / scale), seed)
            }
        };
        let (b, a) = (self.base, self.alt);
        [
            b[0] + (a[0] - b[0]) * t,
            b[1] + (a[1] - b[1]) * t,
            b[2] + (a[2] - b[2]) * t,
        ]
    }

    fn pick(&self, parity: i64) -> [f32; 3] {
        if parity.rem_euclid(2) == 0 {
            self.base
        } else {
            self.alt
        }
    }
}

/// A directional light plus ambient term.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lighting {
    /// Direction towards the light, world frame (normalised when used).
    pub direction: [f32; 3],
    /// Light colour (multiplies the Lambert term).
    pub colour: [f32; 3],
    /// Ambient intensity added to the Lambert term.
    pub ambient: f32,
}

impl Default for Lighting {
    /// White light from above the front of the table (+x, slightly +y, mostly +z), ambient 0.35.
    fn default() -> Self {
        Lighting {
            direction: [0.45, 0.2, 0.87],
            colour: [1.0, 1.0, 1.0],
            ambient: 0.35,
        }
    }
}

impl Lighting {
    /// `clamp(base * (max(0, n.l) * colour + ambient))` as u8, with `normal` (any length; zero
    /// means no Lambert term) and the unit `towards_light` in the same axes.
    pub(super) fn shade(
        &self,
        base: [f32; 3],
        normal: [f32; 3],
        towards_light: [f32; 3],
    ) -> [u8; 3] {
        let dot = |a: [f32; 3], b: [f32; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        let len = dot(normal, normal).sqrt();
        let lambert = if len > 0.0 {
            (dot(normal, towards_light) / len).max(0.0)
        } else {
            0.0
        };
        std::array::from_fn(|k| {
            let c = base[k] * (lambert * self.colour[k] + self.ambient);
            (c.clamp(0.0, 1.0) * 255.0 + 0.5) as u8
        })
    }
}

/// Trilinearly interpolated (smoothstep-eased) hashed lattice values in `[0, 1]`.
fn value_noise(p: [f32; 3], seed: u64) -> f32 {
    let i = p.map(floor_i64);
    let f: [f32; 3] = std::array::from_fn(|k| {
        let t = p[k] - i[k] as f32;
        t * t * (3.0 - 2.0 * t)
    });
    let seed = mix(seed ^ 0x5851_F42D_4C95_7F2D);
    let corner = |dx: i64, dy: i64, dz: i64| {
        lattice(
            i[0].wrapping_add(dx),
            i[1].wrapping_add(dy),
            i[2].wrapping_add(dz),
            seed,
        )
    };
    let lerp = |a: f32, b: f32, t: f32| a + (b - a) * t;
    let x00 = lerp(corner(0, 0, 0), corner(1, 0, 0), f[0]);
    let x10 = lerp(corner(0, 1, 0), corner(1, 1, 0), f[0]);
    let x01 = lerp(corner(0, 0, 1), corner(1, 0, 1), f[0]);
    let x11 = lerp(corner(0, 1, 1), corner(1, 1, 1), f[0]);
    lerp(lerp(x00, x10, f[1]), lerp(x01, x11, f[1]), f[2])
}

/// The value in `[0, 1]` at an integer lattice point.
fn lattice(x: i64, y: i64, z: i64, seed: u64) -> f32 {
    let h = mix(seed
        ^ (x as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (y as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F)
        ^ (z as u64).wrapping_mul(0x1656_67B1_9E37_79F9));
    (h >> 40) as f32 * (1.0 / (1u64 << 24) as f32)
}

/// `floor(x)` as an integer without a libm call (saturating far out; NaN gives 0).
fn floor_i64(x: f32) -> i64 {
    let t = x as i64;
    if (t as f32) > x {
        t.saturating_sub(1)
    } else {
        t
    }
}

/// SplitMix64's finaliser: a cheap, well-mixing 64-bit hash.
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;

    const RED: [f32; 3] = [1.0, 0.0, 0.0];
    const BLUE: [f32; 3] = [0.0, 0.0, 1.0];

    fn with(texture: Texture) -> Material {
        Material {
            base: RED,
            alt: BLUE,
            texture,
        }
    }

    #[test]
    fn checker_alternates_at_its_size() {
        let m = with(Texture::Checker { size: 0.1 });
        let z = 0.752;
        let base = m.colour_at([0.05, 0.05, z]);
        for i in -10..10 {
            for j in -10..10 {
                let p = [(i as f32 + 0.5) * 0.1, (j as f32 + 0.5) * 0.1, z];
                let expect = if (i + j) % 2 == 0 { base } else { other(base) };
                assert_eq!(m.colour_at(p), expect, "{i},{j}");
                // Constant within a square.
                assert_eq!(m.colour_at([p[0] + 0.04, p[1] - 0.04, z]), expect);
            }
        }
        assert_eq!(m.colour_at([0.05, 0.05, 0.05]), RED);
        assert_eq!(
            with(Texture::Checker { size: 0.0 }).colour_at([0.3, 0.1, 0.0]),
            RED
        );
    }

    fn other(c: [f32; 3]) -> [f32; 3] {
        if c == RED { BLUE } else { RED }
    }

    #[test]
    fn stripes_run_across_their_axis() {
        let m = with(Texture::Stripes {
            width: 0.2,
            axis: 1,
        });
        assert_eq!(m.colour_at([5.0, 0.1, -3.0]), RED);
        assert_eq!(m.colour_at([-5.0, 0.3, 9.0]), BLUE);
        assert_eq!(m.colour_at([0.0, -0.1, 0.0]), BLUE);
        assert_eq!(m.colour_at([0.0, -0.3, 0.0]), RED);
    }

    #[test]
    fn noise_is_deterministic_smooth_and_seeded() {
        let a = with(Texture::Noise {
            scale: 0.05,
            seed: 7,
        });
        let b = with(Texture::Noise {
            scale: 0.05,
            seed: 8,
        });
        let mut differs = 0;
        let (mut lo, mut hi) = (f32::MAX, f32::MIN);
        for i in 0..500 {
            let p = [i as f32 * 0.013 - 2.0, (i * 7 % 31) as f32 * 0.021, 0.752];
            let c = a.colour_at(p);
            assert_eq!(c, a.colour_at(p));
            assert!(c.iter().all(|v| (0.0..=1.0).contains(v)));
            lo = lo.min(c[2]);
            hi = hi.max(c[2]);
            if c != b.colour_at(p) {
                differs += 1;
            }
            // Smooth: a 0.1 mm step changes little.
            let d = a.colour_at([p[0] + 1e-4, p[1], p[2]]);
            assert!((d[2] - c[2]).abs() < 0.05);
        }
        assert!(differs > 450, "seeds should give different patterns");
        assert!(hi - lo > 0.5, "noise should span the palette: {lo}..{hi}");
    }

    #[test]
    fn extreme_points_do_not_panic() {
        let textures = [
            Texture::Checker { size: 1e-3 },
            Texture::Stripes {
                width: 1e-3,
                axis: 9,
            },
            Texture::Noise {
                scale: 1e-3,
                seed: 1,
            },
        ];
        for t in textures {
            for p in [
                [1e30, -1e30, 0.0],
                [f32::NAN, f32::INFINITY, -f32::INFINITY],
            ] {
                let c = with(t).colour_at(p);
                assert!(c.iter().all(|v| v.is_nan() || (0.0..=1.0).contains(v)));
            }
        }
    }
}
