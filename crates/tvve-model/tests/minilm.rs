//! MiniLM-L6 against an independent numpy implementation of the same model.
//!
//! The weights are not part of the repository: set `TVVE_MINILM_DIR` to a
//! folder holding `model.safetensors` and `tokenizer.json` of
//! all-MiniLM-L6-v2 (or to its parent, one level up). Without it the tests
//! that need the weights print that they are skipped and pass; the others
//! build a tiny random BERT on disk and run without any download.
//!
//! The reference vectors were computed by `tests/python/minilm_reference.py`
//! (numpy, float64), which reproduces the ids and the raw mean-pool norm
//! (6.17688) that sentence-transformers with torch gives for the first sentence.

use std::path::{Path, PathBuf};
use std::time::Instant;

use tvve_model::text::minilm::{MODEL_FILE, MiniLm, MiniLmError, TOKENIZER_FILE};

/// The variable naming the model folder.
const MODEL_DIR_VAR: &str = "TVVE_MINILM_DIR";

fn model_dir() -> Option<PathBuf> {
    let Some(root) = std::env::var_os(MODEL_DIR_VAR) else {
        println!("skipped: {MODEL_DIR_VAR} is not set");
        return None;
    };
    let found = MiniLm::locate(&root);
    if found.is_none() {
        println!(
            "skipped: no {MODEL_FILE} + {TOKENIZER_FILE} in {} or a folder inside it",
            Path::new(&root).display()
        );
    }
    found
}

fn cosine(a: &[f32], b: &[f32]) -> f64 {
    let dot: f64 = a
        .iter()
        .zip(b)
        .map(|(x, y)| f64::from(*x) * f64::from(*y))
        .sum();
    let norm = |v: &[f32]| v.iter().map(|x| f64::from(*x).powi(2)).sum::<f64>().sqrt();
    dot / (norm(a) * norm(b))
}

fn l2(v: &[f32]) -> f32 {
    v.iter().map(|x| x * x).sum::<f32>().sqrt()
}

#[test]
fn matches_the_numpy_reference() {
    let Some(dir) = model_dir() else { return };
    let start = Instant::now();
    let model = MiniLm::load(&dir).expect("the model in TVVE_MINILM_DIR loads");
    println!("load: {:.3} s", start.elapsed().as_secs_f64());
    assert_eq!(model.hidden_size(), 384);
    let cases: [(&str, &[u32], f32, &[f32]); 2] = [
        (
            "put the sugar in the cupboard",
            &SUGAR_IDS,
            SUGAR_RAW_NORM,
            &SUGAR_EMBEDDING,
        ),
        (
            "Stack 2 blocks, then unscrew the lightbulb!",
            &STACK_IDS,
            STACK_RAW_NORM,
            &STACK_EMBEDDING,
        ),
    ];
    for (sentence, ids, raw_norm, reference) in cases {
        assert_eq!(
            model.tokenize(sentence).expect("tokenizes"),
            ids,
            "ids of {sentence:?}"
        );
        let start = Instant::now();
        let (token_ids, features) = model.token_features(sentence).expect("forward pass");
        println!(
            "forward of {} tokens: {:.2} ms",
            ids.len(),
            start.elapsed().as_secs_f64() * 1e3
        );
        assert_eq!(token_ids, ids);
        assert_eq!(features.len(), ids.len() * 384);
        assert!(features.iter().all(|x| x.is_finite()));
        let raw = model.mean_pooled(sentence).expect("mean pooling");
        assert!(
            (l2(&raw) - raw_norm).abs() < 1e-3,
            "raw norm {} vs {raw_norm}",
            l2(&raw)
        );
        // The mean of the token features is the pooled vector.
        let mean0 = features.iter().step_by(384).sum::<f32>() / ids.len() as f32;
        assert!((mean0 - raw[0]).abs() < 1e-4);
        let embedding = model.sentence_embedding(sentence).expect("embedding");
        assert!((l2(&embedding) - 1.0).abs() < 1e-5);
        let cos = cosine(&embedding, reference);
        println!(
            "1 - cosine to the reference for {sentence:?}: {:.2e}",
            1.0 - cos
        );
        assert!(cos >= 0.9999, "cosine {cos} for {sentence:?}");
    }
    // The first measured norm from sentence-transformers + torch.
    assert!((SUGAR_RAW_NORM - 6.17688).abs() < 1e-4);
}

/// Reference for 'put the sugar in the cupboard', from `tests/python/minilm_reference.py`.
const SUGAR_IDS: [u32; 8] = [101, 2404, 1996, 5699, 1999, 1996, 25337, 102];
const SUGAR_RAW_NORM: f32 = 6.1768823;
#[rustfmt::skip]
const SUGAR_EMBEDDING: [f32; 384] = [
    -0.026444674, -0.042058676, -0.08285212, 0.0048727877, -0.023325032, -0.022372162, 0.044730376,
    0.030157825, 0.0022728164, 0.04596906, 0.0043105497, -0.022134908, -0.07587889, 0.0039010337,
    -0.015621604, -0.0002173985, 0.0077656065, -0.001068087, 0.008657574, -0.035429116, 0.09247663,
    -0.07818927, 0.0917514, 0.06346809, 0.020879107, 0.06521086, 0.061447255, -0.011070691,
    -0.043664098, -0.0027068707, 0.022191243, -0.017018784, -0.035895206, -0.011739548, -0.04202271,
    0.07896764, -0.017697075, 0.0044793664, 0.047765125, -0.07297228, 0.011903921, -0.048240628,
    0.00088182616, 0.066145204, 0.017001288, -0.05029104, -0.015143573, 0.022008559, 0.1076223,
    -0.01908936, -0.035340738, -0.031536747, -0.0017202382, -0.021185026, 0.031455744, 0.061822314,
    -0.0052176416, -0.00013793263, 0.06852486, 0.012566249, -0.041945048, 0.032670733, 0.0051380717,
    0.029589316, 0.00162044, -0.02115217, -0.003204802, 0.069684654, 0.03944868, 0.065069415,
    -0.049061406, 0.012832641, -0.041176446, 0.009141549, 0.02238706, -0.02146521, 0.027866852,
    -0.08681193, 0.0138101345, 0.09929816, -0.029656578, 0.027879143, 0.10010483, 0.080573805,
    -0.061610896, -0.0110217575, 0.13614719, 0.01870695, -0.02137553, -0.05002314, -0.0056106923,
    -0.0067431265, 0.05224944, 0.08345278, -0.055524345, -0.072735645, -0.008938605, -0.07241203,
    -0.0032591652, 0.10618695, 0.012591394, 0.0020194193, 0.04818545, 0.011773415, 0.00038557046,
    0.0029323003, 0.0075608236, 0.06881508, 0.037155453, 0.009822656, 0.00928291, 0.05273338,
    0.018637152, 0.053769935, -0.087967314, 0.021784108, 0.030973349, 0.009764097, -0.05309344,
    0.011466925, -0.02806236, -0.009893141, -0.029160155, -0.02763667, 0.0118924, 0.021286443,
    0.0061551495, -4.107452e-33, 0.0011610165, -0.00013070344, 0.06125059, 0.013551835, 0.022377064,
    0.022983048, -0.039046176, 0.049817894, 0.039615385, 0.07261883, 0.009322706, -0.06572203,
    -0.114555806, -0.015298795, -0.035240155, -0.029453205, -0.013724748, 0.014341572, 0.035202757,
    0.011775216, -0.12056047, -0.02338729, -0.01437036, 0.002858341, 0.021722294, 0.057554934,
    -0.03960576, -0.009968008, 0.06673963, 0.031650294, 0.09828404, 0.02551331, -0.023348344,
    -0.028564097, 0.031068752, -0.022665592, -0.03217847, 0.037328355, 0.0398144, -0.049616836,
    0.05171302, 0.08118155, 0.09115701, 0.005247809, 0.02147643, 0.03989183, 0.06646278,
    0.07270916, 0.059847385, 0.06393499, 0.025535986, -0.022249183, -0.004093758, 0.09363923,
    -0.022145262, -0.03248432, 0.014309693, -0.039213654, 0.067797035, -0.009540057, -0.008160296,
    0.019729104, 0.008879846, 0.00296782, -0.008673907, 0.017806195, -0.08758056, 0.0038547923,
    -0.015241032, -0.09810427, -0.061748695, -0.027771465, -0.019377967, -0.019237211, -0.07899883,
    -0.036446217, 0.00075334293, -0.03974073, -0.082722664, -0.08099234, 0.11169216, -0.11107814,
    -0.025021594, -0.011394655, -0.06778401, 0.06513046, -0.0984688, -0.016161693, 0.05311741,
    0.06859187, -0.11460469, -0.024459627, 0.005929817, -0.0071448456, -0.04769458, 2.9806593e-33,
    0.06383984, -0.09472981, 0.025163615, 0.01816121, 0.044619054, -0.0068779276, 0.03054254,
    -0.10147802, 0.026639221, 0.02546135, 0.012168287, 0.06863979, 0.06129974, 0.02521809,
    0.07288062, 0.14047527, 0.01701914, 0.14594418, -0.05074743, 0.017788293, -0.054339994,
    0.07940767, -0.006927016, 0.013029601, 0.010146814, 0.02402057, 0.12534843, 0.0037494274,
    -0.03945982, -0.029374119, 0.012162289, -0.11825313, -0.06662062, -0.13566287, -0.052185453,
    -0.06445338, -0.0031253204, -0.10323601, -0.047990203, 0.034116287, -0.052182183, 0.055908017,
    -0.048375484, -0.018763632, 0.042264573, 0.031146193, -0.015261826, -0.009557425, 0.025631513,
    0.09222301, 0.005342732, -0.02734533, -0.061639067, 0.02161277, 0.017389726, 0.047406264,
    0.033560675, -0.025384786, 0.004459884, -0.049801607, -0.081469975, -0.025808096, 0.007920922,
    -0.0059846393, 0.0148516, -0.009062366, -0.01488934, 0.04641339, 0.06764508, -0.035712395,
    -0.0026587695, 0.02962285, -0.021684352, -0.079446286, 0.0013905922, 0.0061468617, -0.058144953,
    -0.017129404, -0.022483194, -0.115598075, -0.01681965, 0.020660771, 0.022612317, -0.041985165,
    -0.050848242, -0.070069484, 0.093767725, -0.038030814, -0.091381826, -0.010477969, -0.043126006,
    0.0099050915, 0.046309497, -0.0041456474, 0.0710509, -1.5066318e-08, 0.0033063192, -0.024166534,
    0.07342743, 0.03929538, 0.008997304, 0.031491805, 0.030861864, 0.05610482, 0.016739914,
    -0.015228039, -0.0027776863, 0.12773877, -0.02359408, 0.036796786, -0.046611518, -0.042231712,
    -0.08070132, 0.011069802, -0.07094999, 0.018778488, -0.10170669, 0.01116101, 0.05072036,
    0.03605293, 0.028893078, -0.05964854, 0.06340947, 0.017015157, 0.027406696, 0.100064084,
    0.063116424, 0.028740764, 0.046930235, -0.038853962, -0.04337933, -0.031126143, -0.03309778,
    0.030745162, 0.012886469, -0.09066408, -0.081351414, -0.05401874, -0.0773237, 0.03229406,
    -0.08827251, -0.002596211, 0.0045931675, 0.13226515, -0.0631146, 0.125902, 0.027097674,
    0.03455119, -0.057570297, 0.008821885, 0.06569552, -0.08250487, -0.016897317, -0.00017104302,
    -0.04988252, 0.0072279465, -0.0034081433, -0.06662687, 0.018797373, -0.106573686,
];
/// Reference for 'Stack 2 blocks, then unscrew the lightbulb!', from `tests/python/minilm_reference.py`.
const STACK_IDS: [u32; 15] = [
    101, 9991, 1016, 5991, 1010, 2059, 4895, 11020, 15603, 1996, 2422, 8569, 20850, 999, 102,
];
const STACK_RAW_NORM: f32 = 5.39927;
#[rustfmt::skip]
const STACK_EMBEDDING: [f32; 384] = [
    -0.01184234, -0.029643813, -0.04830389, 0.03622567, -0.06474993, -0.027972898, -0.06852514,
    0.02181832, -0.008390712, 0.027606636, 0.045971453, -0.04404834, -0.06537798, 0.008383532,
    -0.004106081, 0.07754459, -0.13989036, 0.015883822, 0.03501055, -0.01134879, 0.06295548,
    -0.11257023, -4.8496786e-06, -0.014771769, -0.005103965, 0.09479938, -0.079623796, -0.020042576,
    0.028048592, -0.022392256, 0.10035971, -0.0631996, -0.09270364, 0.04451022, -0.0016813773,
    -0.01701075, -0.020164682, -0.022967193, 0.022213304, -0.0034223364, 0.045557845, -0.029885279,
    -0.015598673, -0.045316968, -0.056440044, 0.060836516, 0.007775149, 0.030300818, 0.03973656,
    -0.0452662, 0.070741914, -0.044882756, -0.0009503563, 0.025925485, 0.09821443, 0.012175709,
    0.0150523605, 0.011833805, 0.05207486, 0.019555563, 0.042720344, 0.08747362, 0.015409381,
    0.03032607, 0.06845733, 0.033012968, -0.08429252, 0.00883381, 0.026888309, 0.026614321,
    0.010223947, 0.0005077946, 0.01599186, 0.045205828, 0.04166018, -0.065532036, -0.025372876,
    -0.022747245, -0.028178519, 0.057632424, -0.09158488, -0.0063005253, -0.008819195, 0.16833827,
    0.026771842, -0.0037025465, 0.030468086, 0.024027396, -0.039357133, 0.021483727, -0.09637009,
    0.009504199, 0.061774895, 0.11684554, -0.0038497865, -0.069702834, -0.032048132, -0.08394699,
    -0.13408609, 0.051480044, 0.0007343972, 0.0005217932, -0.005240997, 0.013790423, -0.054762494,
    -0.09502932, -0.067783654, 0.064637646, -0.075097844, -0.07274407, 0.079569265, -0.059789285,
    0.06426134, 0.0974725, -0.037837528, -0.023424212, 0.04748565, 0.014728405, -0.06053216,
    0.050257437, 0.0479447, 0.033086132, 0.023659335, -0.02837958, -0.06295012, -0.045426432,
    0.012704657, -1.0258696e-33, 0.02103899, 0.00028350254, -0.051955663, 0.005287156, 0.07635146,
    -0.01446609, 0.008612213, 0.024111133, -0.038200106, 0.054123048, 0.08796157, -0.050893493,
    0.02566987, 0.019844627, -0.009432369, -0.15395856, 0.06764035, 0.03648175, -0.0049523185,
    -0.020219399, -0.013380989, -0.0027351326, 0.03216245, -0.0055165556, 0.012995288, 0.025324143,
    -0.0020864855, -0.009940055, -0.03647274, 0.03281249, 0.0020289691, 0.033832483, -0.020127667,
    0.08487479, 0.013693691, -0.0022847077, 0.057721652, -0.08103178, -0.019883377, -0.016324943,
    -0.035080396, -0.00014873024, -0.030997207, -0.0019044732, 0.036081377, 0.021203334, -0.0013263943,
    0.0018492916, -0.013272653, -0.037267447, 0.06420247, -0.02443451, -0.018344643, -0.035934534,
    0.034096166, -0.054674253, -0.029711219, 0.043825634, 0.09026343, 0.02055678, 0.013144289,
    0.088181466, -0.038916804, 0.02773829, 0.022617325, -0.024869384, -0.019216597, 0.025097083,
    -0.07053139, -0.06757806, -0.058696803, -0.00297295, 0.020670785, 0.022407237, -0.06242731,
    0.032969818, -0.044209372, -0.026834484, -0.055568773, 0.023302231, 0.06032924, 0.0046830513,
    0.0012706484, -0.10671334, 0.03476737, 0.007713986, 0.001412109, 0.009836815, -0.04246371,
    0.05756635, 0.010216744, -0.01989139, 0.10757021, -0.07420659, 0.04982877, 1.8307606e-33,
    0.04745774, -0.06152029, -0.0528263, -0.030104658, 0.07014511, -0.05584859, -0.028900184,
    -0.09641055, 0.015406032, 0.10767, 8.9557456e-05, 0.045925, -0.071076006, 0.035948317,
    0.028861802, 0.06820412, 0.030719813, 0.04248552, -0.051997043, 0.00019518558, 0.0012620634,
    0.013439956, 0.005458325, 0.08547824, -0.075505465, 0.06199337, 0.10202243, 0.06181433,
    0.03223189, 0.014043393, -0.057286162, -0.06482239, -0.02346824, -0.04460033, -0.034244552,
    0.062733494, 0.008966103, 0.01638557, 0.028494792, -0.11837466, -0.00458881, 0.06738177,
    -0.039149214, -0.07287545, -0.06643235, -0.002368133, -0.022306172, -0.008725817, -0.107222974,
    -0.06659455, -0.08868701, -0.031874023, 0.0057549844, -0.0041553653, -0.030531207, 0.030805921,
    0.048548713, 0.023560427, 0.118818544, -0.037734106, 0.04750044, -0.012716316, 0.023209533,
    0.07139341, 0.0029263357, -0.0427681, 0.036194216, 0.005020825, -0.044426307, -0.016101496,
    0.018151803, 0.09453094, 0.097480945, -0.08777424, 0.031481653, -0.008509203, -0.0012389632,
    0.024472794, 0.0034164072, -0.07470092, -0.012221707, -0.0354735, 0.039685655, -0.0114446115,
    -0.033157792, -0.05806654, -0.008592741, 0.06713909, -0.020401556, -0.05132057, -0.05639374,
    0.037850104, 0.16739672, -0.04872727, 0.08456543, -1.7330091e-08, -0.0030157117, -0.06867718,
    0.06980465, -0.020301927, 0.008686295, 0.046536326, -0.022751313, 0.091285765, -0.007861874,
    -0.1188743, 0.058266625, 0.041728918, 0.041716702, 0.045529608, 0.013355242, 0.036591213,
    -0.05402566, 0.028359454, -0.0025802448, 0.037289098, -0.039210502, -0.073609486, 0.10817174,
    0.05726058, -0.025437465, 0.025686424, 0.022729987, -0.008860113, 0.07405479, 0.00655869,
    0.03526889, 0.027842015, 0.03684701, -0.011662491, 0.024986332, 0.02387341, -0.09597668,
    0.05353617, -0.034477163, 0.03967953, 0.024933968, 0.06408191, -0.003879148, 0.052727576,
    -0.04572186, -0.03690173, -0.059945274, 0.045101676, -0.09180938, 0.03215055, 0.020665474,
    0.013794651, -0.0046955156, 0.026367472, 0.0029004186, -0.10013969, 0.054410856, -0.03388433,
    -0.10331985, 0.039864793, 0.060021937, 0.023827208, 0.022566713, 0.025327584,
];

/// A tiny BERT (hidden 4, 2 heads, 1 layer) with pseudo-random weights,
/// written to a temp folder as safetensors + tokenizer.json + config.json.
struct TinyModel {
    /// The temp folder; the files sit in its subfolder `model`.
    root: PathBuf,
    dir: PathBuf,
    tensors: Vec<(String, Vec<usize>, Vec<f32>)>,
}

const TINY_VOCAB: &[&str] = &[
    "[PAD]", "[UNK]", "[CLS]", "[SEP]", "put", "the", "cup", "##board", "!",
];
const H: usize = 4;
const FF: usize = 8;

impl TinyModel {
    fn new(tag: &str) -> Self {
        let mut seed = 0x2545_f491_u64;
        let mut rand = move |n: usize| -> Vec<f32> {
            (0..n)
                .map(|_| {
                    seed = seed
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    ((seed >> 40) as f32 / (1u64 << 24) as f32 - 0.5) * 1.5
                })
                .collect()
        };
        let mut tensors = Vec::new();
        let mut add = |name: String, shape: Vec<usize>| {
            let data = rand(shape.iter().product());
            tensors.push((name, shape, data));
        };
        add(
            "embeddings.word_embeddings.weight".into(),
            vec![TINY_VOCAB.len(), H],
        );
        add("embeddings.position_embeddings.weight".into(), vec![16, H]);
        add("embeddings.token_type_embeddings.weight".into(), vec![2, H]);
        add("embeddings.LayerNorm.weight".into(), vec![H]);
        add("embeddings.LayerNorm.bias".into(), vec![H]);
        let p = "encoder.layer.0";
        for (name, out, inp) in [
            ("attention.self.query", H, H),
            ("attention.self.key", H, H),
            ("attention.self.value", H, H),
            ("attention.output.dense", H, H),
            ("intermediate.dense", FF, H),
            ("output.dense", H, FF),
        ] {
            add(format!("{p}.{name}.weight"), vec![out, inp]);
            add(format!("{p}.{name}.bias"), vec![out]);
        }
        for name in ["attention.output.LayerNorm", "output.LayerNorm"] {
            add(format!("{p}.{name}.weight"), vec![H]);
            add(format!("{p}.{name}.bias"), vec![H]);
        }
        let root = std::env::temp_dir().join(format!("tvve-minilm-{tag}-{}", std::process::id()));
        let dir = root.join("model");
        std::fs::create_dir_all(&dir).expect("temp dir");
        let vocab: serde_json::Map<String, serde_json::Value> = TINY_VOCAB
            .iter()
            .enumerate()
            .map(|(i, t)| ((*t).to_owned(), i.into()))
            .collect();
        let tokenizer = serde_json::json!({
            "normalizer": {"type": "BertNormalizer", "clean_text": true,
                "handle_chinese_chars": true, "lowercase": true, "strip_accents": null},
            "pre_tokenizer": {"type": "BertPreTokenizer"},
            "post_processor": {"type": "BertProcessing", "sep": ["[SEP]", 3], "cls": ["[CLS]", 2]},
            "model": {"type": "WordPiece", "unk_token": "[UNK]", "continuing_subword_prefix": "##",
                "max_input_chars_per_word": 100, "vocab": vocab}
        });
        std::fs::write(dir.join(TOKENIZER_FILE), tokenizer.to_string()).expect("write tokenizer");
        let config = r#"{"num_attention_heads": 2, "layer_norm_eps": 1e-12, "hidden_act": "gelu"}"#;
        std::fs::write(dir.join("config.json"), config).expect("write config");
        let model = Self { root, dir, tensors };
        model.write_weights();
        model
    }

    fn write_weights(&self) {
        let mut header = serde_json::Map::new();
        let mut data = Vec::new();
        for (name, shape, values) in &self.tensors {
            let start = data.len();
            data.extend(values.iter().flat_map(|v| v.to_le_bytes()));
            let entry = serde_json::json!({"dtype": "F32", "shape": shape, "data_offsets": [start, data.len()]});
            header.insert(name.clone(), entry);
        }
        let json = serde_json::Value::Object(header).to_string();
        let mut bytes = (json.len() as u64).to_le_bytes().to_vec();
        bytes.extend_from_slice(json.as_bytes());
        bytes.extend_from_slice(&data);
        std::fs::write(self.dir.join(MODEL_FILE), bytes).expect("write weights");
    }

    fn get(&self, name: &str) -> Vec<f64> {
        let found = self.tensors.iter().find(|(n, _, _)| n == name);
        found
            .map(|(_, _, v)| v.iter().map(|&x| f64::from(x)).collect())
            .unwrap_or_default()
    }

    /// The same encoder as plain f64 loops, to check the burn version.
    fn reference(&self, ids: &[u32]) -> Vec<Vec<f64>> {
        let norm = |x: &[f64], name: &str| -> Vec<f64> {
            let (g, b) = (
                self.get(&format!("{name}.weight")),
                self.get(&format!("{name}.bias")),
            );
            let mean = x.iter().sum::<f64>() / x.len() as f64;
            let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / x.len() as f64;
            (0..x.len())
                .map(|i| (x[i] - mean) / (var + 1e-12).sqrt() * g[i] + b[i])
                .collect()
        };
        let linear = |x: &[f64], name: &str| -> Vec<f64> {
            let (w, b) = (
                self.get(&format!("{name}.weight")),
                self.get(&format!("{name}.bias")),
            );
            (0..b.len())
                .map(|o| b[o] + (0..x.len()).map(|i| w[o * x.len() + i] * x[i]).sum::<f64>())
                .collect()
        };
        let (word, pos, ty) = (
            self.get("embeddings.word_embeddings.weight"),
            self.get("embeddings.position_embeddings.weight"),
            self.get("embeddings.token_type_embeddings.weight"),
        );
        let x: Vec<Vec<f64>> = ids
            .iter()
            .enumerate()
            .map(|(t, &id)| {
                let e: Vec<f64> = (0..H)
                    .map(|i| word[id as usize * H + i] + pos[t * H + i] + ty[i])
                    .collect();
                norm(&e, "embeddings.LayerNorm")
            })
            .collect();
        let p = "encoder.layer.0";
        let proj = |name: &str| -> Vec<Vec<f64>> {
            x.iter()
                .map(|r| linear(r, &format!("{p}.{name}")))
                .collect()
        };
        let (q, k, v) = (
            proj("attention.self.query"),
            proj("attention.self.key"),
            proj("attention.self.value"),
        );
        let dh = H / 2;
        let mut context = vec![vec![0.0; H]; ids.len()];
        for head in 0..2 {
            let cols = head * dh..(head + 1) * dh;
            for (t, ctx) in context.iter_mut().enumerate() {
                let scores: Vec<f64> = k
                    .iter()
                    .map(|kr| {
                        cols.clone().map(|c| q[t][c] * kr[c]).sum::<f64>() / (dh as f64).sqrt()
                    })
                    .collect();
                let max = scores.iter().cloned().fold(f64::MIN, f64::max);
                let exp: Vec<f64> = scores.iter().map(|s| (s - max).exp()).collect();
                let total: f64 = exp.iter().sum();
                for c in cols.clone() {
                    ctx[c] = exp.iter().zip(&v).map(|(e, vr)| e / total * vr[c]).sum();
                }
            }
        }
        (0..ids.len())
            .map(|t| {
                let attn = linear(&context[t], &format!("{p}.attention.output.dense"));
                let sum: Vec<f64> = (0..H).map(|i| x[t][i] + attn[i]).collect();
                let y = norm(&sum, &format!("{p}.attention.output.LayerNorm"));
                let hidden: Vec<f64> = linear(&y, &format!("{p}.intermediate.dense"))
                    .iter()
                    .map(|&u| 0.5 * u * (1.0 + erf(u / std::f64::consts::SQRT_2)))
                    .collect();
                let out = linear(&hidden, &format!("{p}.output.dense"));
                let sum: Vec<f64> = (0..H).map(|i| y[i] + out[i]).collect();
                norm(&sum, &format!("{p}.output.LayerNorm"))
            })
            .collect()
    }
}

impl Drop for TinyModel {
    fn drop(&mut self) {
        std::fs::remove_dir_all(&self.root).ok();
    }
}

/// erf by its Maclaurin series (|x| < 3) or continued fraction tail, to ~1e-12.
fn erf(x: f64) -> f64 {
    if x.abs() > 3.0 {
        // erfc(x) ~ exp(-x^2) / (x sqrt(pi)) * (1 - 1/(2x^2) + 3/(4x^4)); fine past 3.
        let y = x.abs();
        let tail = (-y * y).exp() / (y * std::f64::consts::PI.sqrt())
            * (1.0 - 0.5 / (y * y) + 0.75 / y.powi(4));
        return x.signum() * (1.0 - tail);
    }
    let mut term = x;
    let mut sum = x;
    for n in 1..200 {
        term *= -x * x / n as f64;
        sum += term / (2 * n + 1) as f64;
    }
    sum * 2.0 / std::f64::consts::PI.sqrt()
}

#[test]
fn tiny_model_matches_plain_loops() {
    let tiny = TinyModel::new("ok");
    let model = MiniLm::load(&tiny.dir).expect("tiny model loads");
    assert_eq!(
        MiniLm::locate(&tiny.root).as_deref(),
        Some(tiny.dir.as_path())
    );
    let (ids, features) = model.token_features("Put the CUPBOARD!").expect("forward");
    assert_eq!(ids, [2, 4, 5, 6, 7, 8, 3]);
    assert_eq!(features.len(), ids.len() * H);
    let reference = tiny.reference(&ids);
    for (t, row) in reference.iter().enumerate() {
        for (i, &r) in row.iter().enumerate() {
            let got = f64::from(features[t * H + i]);
            assert!((got - r).abs() < 1e-4, "token {t} dim {i}: {got} vs {r}");
        }
    }
    let pooled = model.mean_pooled("Put the CUPBOARD!").expect("pooling");
    let embedding = model
        .sentence_embedding("Put the CUPBOARD!")
        .expect("embedding");
    let norm = l2(&pooled);
    for i in 0..H {
        let mean = reference.iter().map(|r| r[i]).sum::<f64>() / ids.len() as f64;
        assert!((f64::from(pooled[i]) - mean).abs() < 1e-4);
        assert!((embedding[i] - pooled[i] / norm).abs() < 1e-6);
    }
    assert!(matches!(
        model.forward_ids(&[2, 99]),
        Err(MiniLmError::Input(_))
    ));
    assert!(matches!(
        model.forward_ids(&[2; 17]),
        Err(MiniLmError::Input(_))
    ));
}

#[test]
fn load_errors_name_the_file_and_tensor() {
    let mut tiny = TinyModel::new("bad");
    let key = "encoder.layer.0.attention.self.query.weight";
    tiny.tensors.retain(|(name, _, _)| name != key);
    tiny.write_weights();
    let err = MiniLm::load(&tiny.dir)
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
    assert!(err.contains(key) && err.contains(MODEL_FILE), "{err}");

    let bias = "encoder.layer.0.intermediate.dense.bias";
    let missing_key = (key.to_owned(), vec![H, H], vec![0.0; H * H]);
    tiny.tensors.push(missing_key);
    tiny.tensors
        .iter_mut()
        .filter(|(n, _, _)| n == bias)
        .for_each(|t| {
            t.1 = vec![3];
            t.2 = vec![0.0; 3];
        });
    tiny.write_weights();
    let err = MiniLm::load(&tiny.dir).err();
    assert!(
        matches!(&err, Some(MiniLmError::TensorShape { name, .. }) if name == bias),
        "{err:?}"
    );

    std::fs::write(tiny.dir.join(TOKENIZER_FILE), "{ not json").expect("overwrite tokenizer");
    let err = MiniLm::load(&tiny.dir).err();
    assert!(
        matches!(&err, Some(MiniLmError::Json { path, .. }) if path.ends_with(TOKENIZER_FILE)),
        "{err:?}"
    );

    let empty = tiny.dir.join("empty");
    std::fs::create_dir_all(&empty).expect("empty dir");
    let err = MiniLm::load(&empty)
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
    assert!(err.contains(TOKENIZER_FILE), "{err}");
    assert!(MiniLm::locate(&empty).is_none());
}
