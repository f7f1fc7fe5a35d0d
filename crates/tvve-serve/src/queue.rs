//! The model worker: one thread owns the loaded run and runs one step at a time (a step already
//! uses every core through rayon, and the burn model is kept on the thread that loaded it rather
//! than shared), fed by a bounded queue.
//!
//! 1. The handler [`Policy::submit`]s a prepared request with its deadline; a full queue is a
//!    503 at once, nothing waits for a slot.
//! 2. The worker takes jobs in order and skips those whose client is gone or whose deadline has
//!    passed (the handler has already answered 504), so a backlog of stale work never delays
//!    fresh requests.
//! 3. A step that fails or panics answers that request with an error; the worker goes on.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, SyncSender, TrySendError, sync_channel};
use std::thread::JoinHandle;
use std::time::Instant;

use axum::http::StatusCode;
use burn::tensor::Device;
use tokio::sync::oneshot;
use tvve_model::ModelConfig;
use tvve_model::pipeline::{Action, StepContext, StepObserver};
use tvve_run::TrainedRun;

use crate::validate::PreparedRequest;
use crate::{ApiError, ServeError};

/// What the server reports about the loaded run.
#[derive(Debug, Clone)]
pub struct PolicyInfo {
    /// The run folder.
    pub run: PathBuf,
    /// The checkpoint the weights came from.
    pub checkpoint: PathBuf,
    /// The model config.
    pub config: ModelConfig,
    /// The run's tasks.
    pub tasks: Vec<String>,
    /// Size of the word vocabulary.
    pub vocabulary: usize,
}

/// A step's result as the worker hands it back.
#[derive(Debug)]
pub struct StepDone {
    /// The action.
    pub action: Action,
    /// Time between submission and the step's start, ms.
    pub queue_wait_ms: f64,
}

type StepResult = Result<StepDone, ApiError>;

struct Job {
    request: PreparedRequest,
    submitted: Instant,
    deadline: Instant,
    reply: oneshot::Sender<StepResult>,
}

/// The model worker and its queue.
pub struct Policy {
    sender: Option<SyncSender<Job>>,
    info: PolicyInfo,
    queue: usize,
    worker: Option<JoinHandle<()>>,
}

impl Policy {
    /// Starts the worker, which loads `run` on `device`; returns once the run is loaded.
    /// `queue` (>= 1) requests may wait while one runs. `observer`, if given, sees every step
    /// (numbered by request) and is finished when the worker stops.
    pub fn spawn(
        run: &Path,
        device: Device,
        queue: usize,
        observer: Option<Box<dyn StepObserver>>,
    ) -> Result<Policy, ServeError> {
        if queue == 0 {
            return Err(ServeError::Option {
                option: "queue".into(),
                message: "must be at least 1".into(),
            });
        }
        let (sender, jobs) = sync_channel::<Job>(queue);
        let (loaded_tx, loaded_rx) = std::sync::mpsc::channel();
        let dir = run.to_path_buf();
        let worker = std::thread::Builder::new()
            .name("tvve-model".into())
            .spawn(move || match TrainedRun::load(&dir, &device) {
                Ok(run) => {
                    let info = PolicyInfo {
                        run: run.dir.clone(),
                        checkpoint: run.checkpoint.clone(),
                        config: run.config.clone(),
                        tasks: run.tasks.clone(),
                        vocabulary: run.vocabulary.len(),
                    };
                    if loaded_tx.send(Ok(info)).is_ok() {
                        work(&run, jobs, observer);
                    }
                }
                Err(source) => {
                    let _ = loaded_tx.send(Err(ServeError::Load {
                        run: dir.display().to_string(),
                        source,
                    }));
                }
            })
            .map_err(|e| ServeError::Worker(format!("cannot start the thread: {e}")))?;
        let info = loaded_rx
            .recv()
            .map_err(|_| ServeError::Worker("stopped while loading the run".into()))??;
        Ok(Policy {
            sender: Some(sender),
            info,
            queue,
            worker: Some(worker),
        })
    }

    /// The loaded run.
    pub fn info(&self) -> &PolicyInfo {
        &self.info
    }

    /// How many requests may wait.
    pub fn queue(&self) -> usize {
        self.queue
    }

    /// Queues a request; its result arrives on the returned channel (unless the deadline
    /// passes first, when the worker drops it unanswered).
    pub fn submit(
        &self,
        request: PreparedRequest,
        deadline: Instant,
    ) -> Result<oneshot::Receiver<StepResult>, ApiError> {
        let (reply, rx) = oneshot::channel();
        let job = Job {
            request,
            submitted: Instant::now(),
            deadline,
            reply,
        };
        let unavailable = |m: String| ApiError::new(StatusCode::SERVICE_UNAVAILABLE, m);
        let sender = self
            .sender
            .as_ref()
            .ok_or_else(|| unavailable("the server is shutting down".into()))?;
        match sender.try_send(job) {
            Ok(()) => Ok(rx),
            Err(TrySendError::Full(_)) => Err(unavailable(format!(
                "the queue is full ({} requests waiting for the model): retry later",
                self.queue
            ))),
            Err(TrySendError::Disconnected(_)) => {
                Err(unavailable("the model worker stopped".into()))
            }
        }
    }
}

impl Drop for Policy {
    fn drop(&mut self) {
        // Closing the queue ends the worker's loop after the step it is in.
        self.sender.take();
        if let Some(worker) = self.worker.take() {
            let _ = worker.join();
        }
    }
}

fn work(run: &TrainedRun, jobs: Receiver<Job>, mut observer: Option<Box<dyn StepObserver>>) {
    for (number, job) in jobs.into_iter().enumerate() {
        if job.reply.is_closed() || Instant::now() >= job.deadline {
            continue;
        }
        let queue_wait_ms = job.submitted.elapsed().as_secs_f64() * 1e3;
        let r = job.request;
        let result = catch_unwind(AssertUnwindSafe(|| {
            let obs = run.observation(r.cloud, r.gripper, &r.instruction, r.task.index, r.step);
            let (action, trace) = run.act_traced(&obs, &r.options)?;
            if let Some(observer) = &mut observer {
                let context = StepContext {
                    task: &r.task.name,
                    instruction: &r.instruction,
                    episode: number,
                    step: r.step,
                    views: r.options.views.name(),
                };
                // A recording that fails must not fail the robot's request.
                if let Err(e) = observer.observe(&context, &obs, &action, &trace) {
                    eprintln!("warning: request {number}: {e}");
                }
            }
            Ok::<_, tvve_run::RunError>(action)
        }));
        let result = match result {
            Ok(Ok(action)) => Ok(StepDone {
                action,
                queue_wait_ms,
            }),
            Ok(Err(e)) => Err(ApiError::new(
                StatusCode::INTERNAL_SERVER_ERROR,
                format!("the model step failed: {e}"),
            )),
            Err(panic) => Err(ApiError::new(
                StatusCode::INTERNAL_SERVER_ERROR,
                format!("the model step panicked: {}", panic_message(&panic)),
            )),
        };
        let _ = job.reply.send(result);
    }
    if let Some(mut observer) = observer
        && let Err(e) = observer.finish()
    {
        eprintln!("warning: {e}");
    }
}

fn panic_message(panic: &Box<dyn std::any::Any + Send>) -> String {
    panic
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| panic.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "(no message)".into())
}
