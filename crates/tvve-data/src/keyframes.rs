//! Keyframe discovery exactly as PerAct's `keypoint_discovery` (`helpers/demo_loading_utils.py`,
//! copied verbatim into ARP and used by RVT-2): a frame is a keyframe when the gripper opens or
//! closes, when the arm has stopped (all joint velocities within 0.1 of zero, the gripper steady,
//! outside a 4-frame buffer after the previous stop), or when it is the last frame; if the last
//! two keyframes are adjacent, the second-to-last is dropped.
//!
//! Python's negative indexing is reproduced: at frames 0 and 1, `demo[i - 1]` and `demo[i - 2]`
//! wrap to the end of the episode, exactly as in the original.

/// What keyframe discovery needs of one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct KeyframeInput<'a> {
    /// `gripper_open` (1.0 open, 0.0 closed).
    pub gripper_open: f64,
    /// The 7 joint velocities.
    pub joint_velocities: &'a [f64],
}

/// PerAct's `stopping_delta`.
pub const STOPPING_DELTA: f64 = 0.1;
/// Frames after a stop during which no new stop is detected.
const STOPPED_BUFFER: i64 = 4;

/// The keyframe indices of an episode (ascending; frame 0 is never one).
pub fn discover_keyframes(frames: &[KeyframeInput<'_>]) -> Vec<usize> {
    discover_keyframes_with(frames, STOPPING_DELTA)
}

/// [`discover_keyframes`] with a custom velocity tolerance.
pub fn discover_keyframes_with(frames: &[KeyframeInput<'_>], stopping_delta: f64) -> Vec<usize> {
    let n = frames.len();
    let mut keyframes = Vec::new();
    let Some(first) = frames.first() else {
        return keyframes;
    };
    let mut prev_gripper_open = first.gripper_open;
    let mut stopped_buffer: i64 = 0;
    for (i, obs) in frames.iter().enumerate() {
        let stopped = is_stopped(frames, i, stopped_buffer, stopping_delta);
        stopped_buffer = if stopped {
            STOPPED_BUFFER
        } else {
            stopped_buffer - 1
        };
        let last = i == n - 1;
        if i != 0 && (obs.gripper_open != prev_gripper_open || last || stopped) {
            keyframes.push(i);
        }
        prev_gripper_open = obs.gripper_open;
    }
    if keyframes.len() > 1 && keyframes[keyframes.len() - 1] - 1 == keyframes[keyframes.len() - 2] {
        keyframes.remove(keyframes.len() - 2);
    }
    keyframes
}

/// `demo[i]` with Python's negative indexing.
fn at<'a, 'b>(frames: &'b [KeyframeInput<'a>], i: isize) -> &'b KeyframeInput<'a> {
    let n = frames.len() as isize;
    &frames[i.rem_euclid(n) as usize]
}

/// PerAct's `_is_stopped`.
fn is_stopped(frames: &[KeyframeInput<'_>], i: usize, stopped_buffer: i64, delta: f64) -> bool {
    let n = frames.len();
    let obs = &frames[i];
    let next_is_not_final = i + 2 == n;
    let i = i as isize;
    let gripper_state_no_change = i + 2 < n as isize
        && obs.gripper_open == at(frames, i + 1).gripper_open
        && obs.gripper_open == at(frames, i - 1).gripper_open
        && at(frames, i - 2).gripper_open == at(frames, i - 1).gripper_open;
    // np.allclose(v, 0, atol=delta): |v| <= delta (+ rtol * 0).
    let small_delta = obs.joint_velocities.iter().all(|v| v.abs() <= delta);
    stopped_buffer <= 0 && small_delta && !next_is_not_final && gripper_state_no_change
}

/// Expected keyframes were checked against a transcription of PerAct's function:
/// ```python
/// def _is_stopped(demo, i, obs, stopped_buffer, delta=0.1):
///     next_is_not_final = i == (len(demo) - 2)
///     gripper_state_no_change = (i < (len(demo) - 2) and
///         (obs.gripper_open == demo[i + 1].gripper_open and
///          obs.gripper_open == demo[i - 1].gripper_open and
///          demo[i - 2].gripper_open == demo[i - 1].gripper_open))
///     small_delta = np.allclose(obs.joint_velocities, 0, atol=delta)
///     return (stopped_buffer <= 0 and small_delta and (not next_is_not_final)
///             and gripper_state_no_change)
/// ```
/// and `keypoint_discovery` as described in the module comment.
#[cfg(test)]
mod tests {
    use super::*;

    const MOVING: [f64; 7] = [0.5; 7];
    const STILL: [f64; 7] = [0.0; 7];

    fn frames<'a>(spec: &[(f64, &'a [f64])]) -> Vec<KeyframeInput<'a>> {
        spec.iter()
            .map(|&(g, v)| KeyframeInput {
                gripper_open: g,
                joint_velocities: v,
            })
            .collect()
    }

    #[test]
    fn gripper_changes_and_the_last_frame_are_keyframes() {
        // Moving throughout; gripper closes at 3, opens at 7; 10 frames.
        let g = [1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0];
        let spec: Vec<(f64, &[f64])> = g.iter().map(|&g| (g, &MOVING[..])).collect();
        assert_eq!(discover_keyframes(&frames(&spec)), vec![3, 7, 9]);
    }

    #[test]
    fn a_stop_is_a_keyframe_and_the_buffer_suppresses_the_next_frames() {
        // Still from frame 3 to 6 (gripper open throughout): 3 is a stop; 4..=6 fall inside the
        // 4-frame buffer (buffer 4 at 3, then 3, 2, 1 at 4, 5, 6 -> not <= 0).
        let mut spec: Vec<(f64, &[f64])> = vec![(1.0, &MOVING[..]); 12];
        for s in spec.iter_mut().take(7).skip(3) {
            s.1 = &STILL[..];
        }
        assert_eq!(discover_keyframes(&frames(&spec)), vec![3, 11]);
        // Still for longer: the buffer is checked before it counts down, so it reaches 0 only
        // when frame 8 is checked, which stops again.
        for s in spec.iter_mut().take(9).skip(3) {
            s.1 = &STILL[..];
        }
        assert_eq!(discover_keyframes(&frames(&spec)), vec![3, 8, 11]);
    }

    #[test]
    fn no_stop_at_the_second_to_last_frame_and_adjacent_last_pair_is_merged() {
        // Still only at frame n-2: `next_is_not_final` forbids a stop there.
        let mut spec: Vec<(f64, &[f64])> = vec![(1.0, &MOVING[..]); 8];
        spec[6].1 = &STILL[..];
        assert_eq!(discover_keyframes(&frames(&spec)), vec![7]);
        // Gripper change at n-2 and the last frame: adjacent, so n-2 is dropped.
        let mut spec: Vec<(f64, &[f64])> = vec![(1.0, &MOVING[..]); 8];
        spec[6].0 = 0.0;
        spec[7].0 = 0.0;
        assert_eq!(discover_keyframes(&frames(&spec)), vec![7]);
    }

    #[test]
    fn velocity_tolerance_is_inclusive_and_gripper_must_be_steady() {
        let edge = [0.1; 7];
        let mut spec: Vec<(f64, &[f64])> = vec![(1.0, &MOVING[..]); 10];
        spec[4].1 = &edge[..];
        assert_eq!(discover_keyframes(&frames(&spec)), vec![4, 9]);
        // Same stop, but the gripper changed at frame 3: no steady gripper at 4 (demo[i-1] differs).
        for s in spec.iter_mut().skip(3) {
            s.0 = 0.0;
        }
        assert_eq!(discover_keyframes(&frames(&spec)), vec![3, 9]);
    }

    #[test]
    fn python_negative_indexing_at_the_start() {
        // Frame 1 still with the gripper open at frame 1, 2, 0 and at the end (demo[-1]): PerAct
        // reads demo[i - 2] = demo[-1] and calls it a stop.
        let mut spec: Vec<(f64, &[f64])> = vec![(1.0, &MOVING[..]); 6];
        spec[1].1 = &STILL[..];
        assert_eq!(discover_keyframes(&frames(&spec)), vec![1, 5]);
        // With the gripper closed at the end, demo[-1] differs and frame 1 is no stop.
        spec[5].0 = 0.0;
        assert_eq!(discover_keyframes(&frames(&spec)), vec![5]);
        assert!(discover_keyframes(&[]).is_empty());
    }
}
