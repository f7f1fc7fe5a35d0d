//! Which of the run's tasks a request acts as: the one it names, the run's only task, or the
//! task whose name shares the most words with the instruction (the reply then says
//! `task_inferred`). An unknown name, or an instruction that shares no word with any task of a
//! multi-task run, is a 422 listing the tasks.

use tvve_model::text::words;

use crate::ApiError;

/// Short words that say nothing about the task (`put_block_in_bin`, "put the block in the bin").
const IGNORED: [&str; 9] = ["a", "an", "the", "to", "in", "on", "at", "of", "and"];

/// The task a request acts as.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TaskChoice {
    /// Its index in the run's task list.
    pub index: usize,
    /// Its name.
    pub name: String,
    /// Whether the request left it out.
    pub inferred: bool,
}

/// Chooses the task for `requested` (the request's `task` field) and `instruction`.
pub fn choose_task(
    requested: Option<&str>,
    instruction: &str,
    tasks: &[String],
) -> Result<TaskChoice, ApiError> {
    let listing = || tasks.join(", ");
    if let Some(name) = requested {
        return match tasks.iter().position(|t| t == name) {
            Some(index) => Ok(TaskChoice {
                index,
                name: name.to_string(),
                inferred: false,
            }),
            None => Err(ApiError::invalid(
                "task",
                format!(
                    "`{name}` is not a task of this run; its tasks: {}",
                    listing()
                ),
            )),
        };
    }
    if let [only] = tasks {
        return Ok(TaskChoice {
            index: 0,
            name: only.clone(),
            inferred: true,
        });
    }
    let said: Vec<String> = words(instruction).collect();
    let mut best: Option<(usize, usize, f64)> = None;
    for (i, task) in tasks.iter().enumerate() {
        // `words` splits at `_` too (it is not alphanumeric).
        let own: Vec<String> = words(task)
            .filter(|w| !IGNORED.contains(&w.as_str()))
            .collect();
        let shared = own.iter().filter(|w| said.contains(w)).count();
        let fraction = shared as f64 / own.len().max(1) as f64;
        if shared > 0 && best.is_none_or(|(_, s, f)| (shared, fraction) > (s, f)) {
            best = Some((i, shared, fraction));
        }
    }
    match best {
        Some((index, _, _)) => Ok(TaskChoice {
            index,
            name: tasks[index].clone(),
            inferred: true,
        }),
        None => Err(ApiError::invalid(
            "task",
            format!(
                "no task given and the instruction `{instruction}` shares no word with any task \
                 name; name one of: {}",
                listing()
            ),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tasks(names: &[&str]) -> Vec<String> {
        names.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn named_single_and_inferred_tasks() {
        let run = tasks(&["open_drawer", "pick_and_lift", "put_block_in_bin"]);
        let c = choose_task(Some("pick_and_lift"), "whatever", &run).unwrap();
        assert_eq!((c.index, c.inferred), (1, false));

        let c = choose_task(None, "Put the red block in the bin.", &run).unwrap();
        assert_eq!((c.name.as_str(), c.inferred), ("put_block_in_bin", true));
        let c = choose_task(None, "open the top drawer", &run).unwrap();
        assert_eq!(c.name, "open_drawer");
        // Two words of pick_and_lift beat one of put_block_in_bin.
        let c = choose_task(None, "pick up the block and lift it", &run).unwrap();
        assert_eq!(c.name, "pick_and_lift");

        let one = tasks(&["reach_target"]);
        let c = choose_task(None, "anything at all", &one).unwrap();
        assert_eq!((c.index, c.inferred), (0, true));
    }

    #[test]
    fn unknown_or_unguessable_tasks_list_the_run_tasks() {
        let run = tasks(&["open_drawer", "pick_and_lift"]);
        let e = choose_task(Some("open_door"), "open the door", &run).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("task"));
        assert!(
            e.message.contains("open_door") && e.message.contains("open_drawer, pick_and_lift")
        );
        let e = choose_task(None, "wave hello", &run).unwrap_err();
        assert!(e.message.contains("shares no word"), "{e}");
    }
}
