//! Average rank over tasks (the paper's "Avg. Rank" column): on each task the policies are
//! ranked by mean success (1 = best; ties share the mean of their ranks), then ranks are
//! averaged over the tasks every report has.

use crate::EvalReport;

/// The average rank of each report, in input order.
pub fn average_ranks(reports: &[&EvalReport]) -> Vec<f64> {
    let Some(first) = reports.first() else {
        return Vec::new();
    };
    let tasks: Vec<&String> = first
        .tasks
        .keys()
        .filter(|t| reports.iter().all(|r| r.tasks.contains_key(*t)))
        .collect();
    let mut sums = vec![0.0; reports.len()];
    for task in &tasks {
        let scores: Vec<f64> = reports
            .iter()
            .map(|r| r.tasks[*task].success_mean)
            .collect();
        for (i, rank) in ranks(&scores).into_iter().enumerate() {
            sums[i] += rank;
        }
    }
    sums.iter().map(|s| s / tasks.len().max(1) as f64).collect()
}

/// Ranks of `scores`, higher is better, ties averaged.
pub fn ranks(scores: &[f64]) -> Vec<f64> {
    scores
        .iter()
        .map(|&s| {
            let better = scores.iter().filter(|&&o| o > s).count() as f64;
            let equal = scores.iter().filter(|&&o| o == s).count() as f64;
            better + (equal + 1.0) / 2.0
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ties_share_ranks() {
        assert_eq!(ranks(&[90.0, 50.0, 90.0, 10.0]), vec![1.5, 3.0, 1.5, 4.0]);
        assert_eq!(ranks(&[0.0, 0.0]), vec![1.5, 1.5]);
    }
}
