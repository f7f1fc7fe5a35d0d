//! The coarse-to-fine TVVE step (DESIGN.md "data path"), joining the burn modules with the
//! host-side geometry: crop and place the cloud in the cube, render the 3 fixed views, MVT-1,
//! stage-1 point, zoom, MVEP views (or fixed / random ones, for the ablations), render them,
//! MVT-2, the action head, and the action in the world frame.
//!
//! [`Tvve::losses`] is the teacher-forced training pass (every loss of Eq. L_s1 per sample, plus
//! the TaskMoE terms and what stage 2's rewards need); [`Tvve::act`] is greedy inference.

mod inputs;
mod observer;
mod step;
mod teacher;
mod types;

pub use inputs::{ActionTarget, Language, Observation, Prepared, prepare_stage1, prepare_stage2};
pub use observer::{ObserverError, StepContext, StepObserver};
pub use types::{ActTrace, Action, LossTerms, StageTimings, StepOptions, StepOutput, ViewSource};

use burn::module::Module;
use burn::nn::{Embedding, EmbeddingConfig};
use burn::tensor::Device;

use crate::head::ActionHead;
use crate::mvep::Mvep;
use crate::mvt::Mvt;
use crate::{ModelConfig, TextEncoderKind};

/// Channels of a rendered view (RVT-2: xyz, rgb, depth, view index, row, column).
pub const INPUT_CHANNELS: usize = tvve_render::FEATURE_CHANNELS;

/// The whole TVVE model.
#[derive(Module, Debug)]
pub struct Tvve {
    /// Stage 1 (fixed views).
    pub mvt1: Mvt,
    /// Stage 2 (K views).
    pub mvt2: Mvt,
    /// The view policy.
    pub mvep: Mvep,
    /// The action head.
    pub head: ActionHead,
    /// The learned word embedding (absent with MiniLM features).
    pub words: Option<Embedding>,
}

impl Tvve {
    /// A freshly initialised model. `vocabulary` is the number of word ids (learned text encoder;
    /// ignored for MiniLM). burn initialises parameters lazily, on first use, from the backend's
    /// global generator; every parameter is touched here, in module order, so that a seed set
    /// just before fixes every weight whatever runs afterwards (otherwise two models built in a
    /// row draw their weights interleaved with each other, in the order they are first used).
    pub fn new(config: &ModelConfig, vocabulary: usize, device: &Device) -> Self {
        let words = match config.text.encoder {
            TextEncoderKind::Learned => Some(
                EmbeddingConfig::new(vocabulary.max(2), config.text.embedding_dim).init(device),
            ),
            TextEncoderKind::Minilm => None,
        };
        let model = Tvve {
            mvt1: Mvt::new(config, 3, device),
            mvt2: Mvt::new(config, config.mvep.views, device),
            mvep: Mvep::new(config, device),
            head: ActionHead::new(config, device),
            words,
        };
        initialise_in_order(&model);
        model
    }
}

/// Forces the lazy initialisation of every float parameter, sequentially in module order.
fn initialise_in_order<M: Module>(module: &M) {
    struct Touch;
    impl burn::module::ModuleVisitor for Touch {
        fn visit_float<const D: usize>(
            &mut self,
            param: &burn::module::Param<burn::tensor::Tensor<D>>,
        ) {
            let _ = param.val();
        }
    }
    module.visit(&mut Touch);
}
