//! [`ModelConfig::validate`]: the range of every size and weight, then the relations between
//! fields. The ranges are wide (at least four times the `paper` preset) but finite: a config is
//! outside data, and one corrupted number (`width = 4294967296`) must be an error naming the
//! field, not an out-of-memory abort while the model is built or an overflow in what is
//! derived from it (`tvve bench model`'s MAC estimate).

use super::ModelConfig;
use crate::ModelError;

/// The most patches along one side of a view (`paper`: 16); the attention cost grows with the
/// fourth power of it.
pub const MAX_PATCHES_PER_SIDE: usize = 64;

impl ModelConfig {
    /// Every size field with its accepted range `min..=max`.
    fn size_ranges(&self) -> [(&'static str, usize, usize, usize); 26] {
        let (m, v, h, t) = (&self.moe, &self.mvep, &self.head, &self.text);
        [
            ("image_size", self.image_size, 1, 1024),
            ("patch_size", self.patch_size, 1, 1024),
            ("patch_channels", self.patch_channels, 4, 1024),
            ("width", self.width, 1, 4096),
            ("depth", self.depth, 2, 64),
            ("heads", self.heads, 1, 256),
            ("ff_mult", self.ff_mult, 1, 16),
            ("feature_channels", self.feature_channels, 1, 1024),
            ("num_tasks", self.num_tasks, 1, 4096),
            ("search_grid", self.search_grid, 1, 1024),
            ("moe.layers", m.layers, 0, 16),
            ("moe.experts", m.experts, 0, 256),
            ("moe.gates", m.gates, 0, 256),
            ("moe.top_k", m.top_k, 0, 256),
            ("moe.min_capacity", m.min_capacity, 0, 1 << 16),
            ("moe.expert_ff_mult", m.expert_ff_mult, 1, 16),
            ("mvep.views", v.views, 1, 16),
            ("mvep.points", v.points, 1, 1 << 16),
            ("mvep.hidden", v.hidden, 1, 4096),
            ("head.width", h.width, 1, 4096),
            ("head.layers", h.layers, 0, 64),
            ("head.heads", h.heads, 1, 256),
            ("head.rotation_bins", h.rotation_bins, 2, 360),
            ("head.teacher_noise_bins", h.teacher_noise_bins, 0, 180),
            ("text.max_tokens", t.max_tokens, 1, 512),
            ("text.embedding_dim", t.embedding_dim, 1, 4096),
        ]
    }

    /// Every float field (all must be finite).
    fn floats(&self) -> [(&'static str, f64); 10] {
        let m = &self.moe;
        [
            ("zoom", self.zoom),
            ("zoom_noise", self.zoom_noise),
            ("moe.capacity_factor", m.capacity_factor),
            ("moe.gate_balance", m.gate_balance),
            ("moe.expert_balance", m.expert_balance),
            ("moe.gate_entropy", m.gate_entropy),
            ("moe.expert_entropy", m.expert_entropy),
            ("moe.semantic", m.semantic),
            ("mvep.r_min", self.mvep.r_min),
            ("mvep.r_max", self.mvep.r_max),
        ]
    }

    /// Checks the range of every field and the relations between fields, naming the offending
    /// one.
    pub fn validate(&self) -> Result<(), ModelError> {
        let bad = |field: &str, value: String, why: &str| {
            Err(ModelError::Config {
                source_name: self.name.clone(),
                message: format!("{field} = {value}: {why}"),
            })
        };
        for (field, value, min, max) in self.size_ranges() {
            if !(min..=max).contains(&value) {
                return bad(
                    field,
                    value.to_string(),
                    &format!("must be in {min}..={max}"),
                );
            }
        }
        for (field, value) in self.floats() {
            if !value.is_finite() {
                return bad(field, value.to_string(), "must be finite");
            }
        }
        if self.moe.capacity_factor <= 0.0 {
            let cf = self.moe.capacity_factor.to_string();
            return bad("moe.capacity_factor", cf, "must be positive");
        }
        if !self.image_size.is_multiple_of(self.patch_size) {
            return bad(
                "image_size",
                self.image_size.to_string(),
                &format!(
                    "must be a positive multiple of patch_size {}",
                    self.patch_size
                ),
            );
        }
        if !self.width.is_multiple_of(self.heads) {
            return bad("heads", self.heads.to_string(), "must divide width");
        }
        let wanted_proprio = 3 + self.proprio_time as usize;
        if self.proprio_dim != wanted_proprio {
            return bad(
                "proprio_dim",
                self.proprio_dim.to_string(),
                &format!(
                    "must be {wanted_proprio} with proprio_time = {} (gripper open, two fingers{})",
                    self.proprio_time,
                    if self.proprio_time { ", time step" } else { "" }
                ),
            );
        }
        if self.head.teacher_noise_bins * 2 >= self.head.rotation_bins {
            return bad(
                "head.teacher_noise_bins",
                self.head.teacher_noise_bins.to_string(),
                "must be below half of head.rotation_bins",
            );
        }
        if self.depth < 2 || !self.depth.is_multiple_of(2) {
            return bad("depth", self.depth.to_string(), "must be even and >= 2");
        }
        if !self.patch_channels.is_multiple_of(4) {
            return bad(
                "patch_channels",
                self.patch_channels.to_string(),
                "must be a positive multiple of 4 (GroupNorm(4))",
            );
        }
        if self.zoom <= 0.0 {
            return bad("zoom", self.zoom.to_string(), "must be positive");
        }
        let m = &self.moe;
        if m.enabled && (m.experts == 0 || m.gates == 0 || m.top_k == 0 || m.top_k > m.experts) {
            return bad(
                "moe.top_k",
                m.top_k.to_string(),
                "needs 1 <= top_k <= experts and at least one gate",
            );
        }
        if m.enabled && !self.width.is_multiple_of(self.heads) {
            return bad(
                "moe",
                "heads".into(),
                "cross-attention heads must divide width",
            );
        }
        let v = &self.mvep;
        if !(v.r_min > 0.0 && v.r_max > v.r_min) {
            return bad(
                "mvep.r_min",
                format!("{} (r_max {})", v.r_min, v.r_max),
                "needs 0 < r_min < r_max",
            );
        }
        if !self.head.width.is_multiple_of(self.head.heads) {
            return bad(
                "head.heads",
                self.head.heads.to_string(),
                "must divide head.width",
            );
        }
        if self.patches_per_side() > MAX_PATCHES_PER_SIDE {
            return bad(
                "patch_size",
                self.patch_size.to_string(),
                &format!(
                    "image_size {} / patch_size is more than {MAX_PATCHES_PER_SIDE} patches per side",
                    self.image_size
                ),
            );
        }
        Ok(())
    }
}
