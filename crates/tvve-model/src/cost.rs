//! An analytic estimate of the multiply-accumulates of one inference step (both MVTs, TaskMoE
//! with its top-k sparsity, MVEP, the head, the decoders), for the model benchmark. It counts
//! matrix products and convolutions, which dominate; norms, softmaxes and rendering are left out.

use crate::{HeadKind, ModelConfig};

/// MACs of one keyframe step, by part.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct StepMacs {
    /// MVT-1 (3 views) including its TaskMoE layers and decoder.
    pub mvt1: u64,
    /// MVT-2 (K views) including TaskMoE, without decoding.
    pub mvt2: u64,
    /// MVEP.
    pub mvep: u64,
    /// The action head and the stage-2 decoder.
    pub head: u64,
}

impl StepMacs {
    /// Sum of the parts.
    pub fn total(&self) -> u64 {
        self.mvt1 + self.mvt2 + self.mvep + self.head
    }
}

/// The estimate for `config`.
pub fn step_macs(config: &ModelConfig) -> StepMacs {
    let c = config;
    let (d, pc, ch) = (
        c.width as u64,
        c.patch_channels as u64,
        c.feature_channels as u64,
    );
    let np = c.patches_per_side().pow(2) as u64;
    let (p, l) = (c.patch_size as u64, c.text.max_tokens as u64);
    let half = (c.depth / 2) as u64;
    let ff = c.ff_mult as u64;
    let decoder = |views: u64| {
        let r2 = p * p;
        views * np * (ch * ch * 9 + ch * 9 + ch * ch * 9 + ch * 9 * r2)
    };
    let mvt = |views: u64| {
        let t = views * np;
        let block =
            |tokens: u64, span: u64| tokens * (4 * d * d + 2 * ff * d * d) + tokens * span * 2 * d;
        let mut macs = t * 10 * p * p * pc + t * 2 * pc * d + l * c.language_dim() as u64 * d;
        macs += half * block(t, np) + half * block(t + l, t + l);
        if c.moe.enabled {
            let m = &c.moe;
            let (g, e, k) = (m.gates as u64, m.experts as u64, m.top_k as u64);
            let per_layer = t * d * d * 2
                + l * d * d * 2
                + t * l * 2 * d
                + t * d * g
                + t * d * g * e
                + t * k * 2 * m.expert_ff_mult as u64 * d * d;
            macs += m.layers as u64 * per_layer;
        }
        macs + t * d * ch
    };
    let k = c.mvep.views as u64;
    let h = c.mvep.hidden as u64;
    let mvep = c.mvep.points as u64 * (6 * 64 + 64 * 128 + 128 * 128 + 128)
        + 128 * h
        + k * (h * h + h * 10)
        + h * h
        + h;
    let w = c.head.width as u64;
    let head = match c.head.kind {
        HeadKind::Autoregressive => {
            let positions = 2 + 2 * k + 5;
            // Greedy decoding runs the token stream 1 + 4 + 1 times (stage-2 point, four
            // feedbacks, final logits).
            6 * c.head.layers as u64 * positions * (12 * w * w + positions * 2 * w)
                + decoder(k)
                + w * ch
        }
        HeadKind::Rvt2 => {
            let f = 2 * k * ch;
            3 * (f * 2 * w + 2 * w * c.head.rotation_bins as u64) + f * 2 * w + decoder(k)
        }
    };
    StepMacs {
        mvt1: mvt(3) + decoder(3),
        mvt2: mvt(k),
        mvep,
        head,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_costs_more_than_small_and_moe_is_sparse() {
        let small = step_macs(&ModelConfig::small()).total();
        let paper = step_macs(&ModelConfig::paper()).total();
        assert!(paper > 10 * small, "{paper} vs {small}");
        // Doubling the expert pool leaves the expert FFN cost unchanged (top-k, not N_E).
        let mut wide = ModelConfig::small();
        wide.moe.experts *= 2;
        let grow = step_macs(&wide).total() - small;
        let expert_heads = 2 * 3 * 196 * 128 * 4 * 8; // only the gate-expert projection grows
        assert!(grow <= expert_heads as u64, "{grow}");
    }

    /// The largest config `validate` accepts, both heads: the estimate must not overflow (a
    /// fuzzed `image_size = 65536` did, before the config had limits).
    #[test]
    fn the_largest_valid_config_does_not_overflow() {
        let mut c = ModelConfig::paper();
        (c.image_size, c.patch_size, c.patch_channels) = (1024, 16, 1024);
        (c.width, c.depth, c.heads, c.ff_mult) = (4096, 64, 256, 16);
        (c.feature_channels, c.search_grid, c.num_tasks) = (1024, 1024, 4096);
        let m = &mut c.moe;
        (m.layers, m.experts, m.gates, m.top_k, m.expert_ff_mult) = (16, 256, 256, 256, 16);
        (c.mvep.views, c.mvep.points, c.mvep.hidden) = (16, 1 << 16, 4096);
        (
            c.head.width,
            c.head.layers,
            c.head.heads,
            c.head.rotation_bins,
        ) = (4096, 64, 256, 360);
        (c.text.max_tokens, c.text.embedding_dim) = (512, 4096);
        for kind in [HeadKind::Autoregressive, HeadKind::Rvt2] {
            c.head.kind = kind;
            c.validate().unwrap();
            let m = step_macs(&c);
            assert!(m.total() > step_macs(&ModelConfig::paper()).total());
        }
    }
}
