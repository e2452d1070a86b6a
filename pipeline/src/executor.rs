//! Executors run the instances of a plan in an order that respects their dependencies. The
//! local one runs independent instances on `jobs` threads. A cluster executor (Slurm) fits the
//! same trait: every instance is self-contained (its key is recomputed from the store, the
//! per-key lock makes a duplicate harmless), so it can be submitted as one job running
//! `mmots run SPEC --only ID` with `--dependency=afterok:` on the jobs of its inputs; see
//! docs/guide.md "On a Slurm cluster".

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Condvar, Mutex};

use crate::stage::StageError;

/// How one task ended.
#[derive(Debug, Clone, PartialEq)]
pub enum TaskState<T> {
    /// It ran (or was found done) and returned this.
    Done(T),
    /// It returned an error.
    Failed(StageError),
    /// A dependency did not finish.
    Skipped,
    /// The run was interrupted before it started.
    Cancelled,
}

/// Runs tasks with dependencies.
pub trait Executor {
    /// Run every task `i` once all of `deps[i]` are `Done`, calling `work(i)`. Every dependency
    /// index is smaller than its user's. Of the tasks ready at once, one of higher `rank[i]`
    /// starts first (equal ranks: the lower index; see [`ranks`]). After `cancel` is set no
    /// new task starts; running ones are expected to notice it themselves.
    fn execute<T: Send>(
        &self,
        deps: &[Vec<usize>],
        rank: &[u64],
        work: &(dyn Fn(usize) -> Result<T, StageError> + Sync),
        cancel: &AtomicBool,
    ) -> Vec<TaskState<T>>;
}

/// The weight of each task's longest chain of users: `weight[i]` plus the largest rank among
/// the tasks that depend on it (`deps` as for [`Executor::execute`]). Started in this order, a
/// long chain of heavy tasks (a training, the learners on its data sets) does not wait behind
/// light tasks that only feed the end of the run (list scheduling by critical path).
pub fn ranks(deps: &[Vec<usize>], weight: &[u64]) -> Vec<u64> {
    let mut below = vec![0u64; deps.len()];
    let mut rank = vec![0u64; deps.len()];
    for i in (0..deps.len()).rev() {
        rank[i] = weight[i] + below[i];
        for &d in &deps[i] {
            below[d] = below[d].max(rank[i]);
        }
    }
    rank
}

/// `chain` (from [`ranks`]) with its ties broken by each task's own work (`own`, in its kind's
/// units): of two ready tasks with chains of the same weight the one with more work of its own
/// starts first (longest processing time first), so that of a MAIDT of 6000 steps, a CQL of
/// 3000 and a BC of 1000 on the same data set, each of whose evaluations weighs the same, the
/// MAIDT starts first. A longer chain still goes before any tie.
pub fn tie_broken(chain: &[u64], own: &[u64]) -> Vec<u64> {
    const OWN_BITS: u32 = 24;
    chain
        .iter()
        .zip(own)
        .map(|(&c, &o)| c.saturating_mul(1 << OWN_BITS).saturating_add(o.min((1 << OWN_BITS) - 1)))
        .collect()
}

/// Threads on this machine.
#[derive(Debug, Clone, Copy)]
pub struct LocalExecutor {
    /// Tasks at once.
    pub jobs: usize,
}

enum Slot<T> {
    Waiting,
    Running,
    Finished(TaskState<T>),
}

impl Executor for LocalExecutor {
    fn execute<T: Send>(
        &self,
        deps: &[Vec<usize>],
        rank: &[u64],
        work: &(dyn Fn(usize) -> Result<T, StageError> + Sync),
        cancel: &AtomicBool,
    ) -> Vec<TaskState<T>> {
        let n = deps.len();
        assert_eq!(rank.len(), n, "a rank for every task");
        let state: Mutex<Vec<Slot<T>>> = Mutex::new((0..n).map(|_| Slot::Waiting).collect());
        let wake = Condvar::new();
        let jobs = self.jobs.max(1).min(n.max(1));
        std::thread::scope(|s| {
            for _ in 0..jobs {
                s.spawn(|| loop {
                    // Pick the runnable task of the highest rank (the first of them), settle the
                    // ones that can never run.
                    let mut st = state.lock().unwrap_or_else(|e| e.into_inner());
                    let pick = loop {
                        let mut pick = None;
                        let mut waiting = false;
                        for i in 0..n {
                            if !matches!(st[i], Slot::Waiting) {
                                continue;
                            }
                            if cancel.load(Ordering::Relaxed) {
                                st[i] = Slot::Finished(TaskState::Cancelled);
                                continue;
                            }
                            let mut ready = true;
                            let mut dead = false;
                            for &d in &deps[i] {
                                match &st[d] {
                                    Slot::Finished(TaskState::Done(_)) => {}
                                    Slot::Finished(_) => dead = true,
                                    _ => ready = false,
                                }
                            }
                            if dead {
                                st[i] = Slot::Finished(TaskState::Skipped);
                            } else if ready && pick.is_none_or(|p: usize| rank[i] > rank[p]) {
                                // A task picked before stays waiting.
                                waiting |= pick.is_some();
                                pick = Some(i);
                            } else {
                                waiting = true;
                            }
                        }
                        if let Some(i) = pick {
                            st[i] = Slot::Running;
                            break Some(i);
                        }
                        let running = st.iter().any(|x| matches!(x, Slot::Running));
                        if !waiting && !running {
                            break None;
                        }
                        st = wake.wait(st).unwrap_or_else(|e| e.into_inner());
                    };
                    drop(st);
                    let Some(i) = pick else {
                        wake.notify_all();
                        return;
                    };
                    let r = match work(i) {
                        Ok(v) => TaskState::Done(v),
                        Err(e) => TaskState::Failed(e),
                    };
                    state.lock().unwrap_or_else(|e| e.into_inner())[i] = Slot::Finished(r);
                    wake.notify_all();
                });
            }
        });
        state
            .into_inner()
            .unwrap_or_else(|e| e.into_inner())
            .into_iter()
            .map(|s| match s {
                Slot::Finished(r) => r,
                _ => TaskState::Cancelled,
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::AtomicUsize;

    #[test]
    fn respects_dependencies_and_skips_after_failure() {
        // 0 -> 1 -> 3, 0 -> 2 (fails) -> 4
        let deps = vec![vec![], vec![0], vec![0], vec![1], vec![2]];
        let order = Mutex::new(Vec::new());
        let work = |i: usize| {
            order.lock().unwrap().push(i);
            if i == 2 {
                Err("boom".into())
            } else {
                Ok(i * 10)
            }
        };
        let r = LocalExecutor { jobs: 3 }.execute(&deps, &[0; 5], &work, &AtomicBool::new(false));
        assert_eq!(r[0], TaskState::Done(0));
        assert_eq!(r[3], TaskState::Done(30));
        assert_eq!(r[2], TaskState::Failed("boom".into()));
        assert_eq!(r[4], TaskState::Skipped);
        let o = order.lock().unwrap();
        let pos = |x| o.iter().position(|&y| y == x).unwrap();
        assert!(pos(0) < pos(1) && pos(1) < pos(3));
    }

    #[test]
    fn runs_independent_tasks_in_parallel_and_stops_on_cancel() {
        let deps = vec![vec![]; 4];
        let live = AtomicUsize::new(0);
        let peak = AtomicUsize::new(0);
        let work = |_| {
            let now = live.fetch_add(1, Ordering::SeqCst) + 1;
            peak.fetch_max(now, Ordering::SeqCst);
            std::thread::sleep(std::time::Duration::from_millis(50));
            live.fetch_sub(1, Ordering::SeqCst);
            Ok(())
        };
        LocalExecutor { jobs: 2 }.execute(&deps, &[0; 4], &work, &AtomicBool::new(false));
        assert_eq!(peak.load(Ordering::SeqCst), 2);
        let r = LocalExecutor { jobs: 2 }.execute(&deps, &[0; 4], &work, &AtomicBool::new(true));
        assert!(r.iter().all(|s| *s == TaskState::Cancelled));
    }

    /// Of the ready tasks the one of the highest rank starts first; a chain of heavy tasks
    /// ranks above light tasks that were ready before it in plan order.
    #[test]
    fn the_longest_chain_starts_first() {
        // 0 -> {1, 2, 3, 4}; 4 (heavy) -> 5 (heavy) -> 6; 1, 2, 3 -> 6. Plan order would start
        // 1, 2, 3 before 4 on one thread.
        let deps = vec![vec![], vec![0], vec![0], vec![0], vec![0], vec![4], vec![1, 2, 3, 5]];
        let rank = ranks(&deps, &[1, 1, 1, 1, 100, 100, 1]);
        assert_eq!(rank, vec![202, 2, 2, 2, 201, 101, 1]);
        let order = Mutex::new(Vec::new());
        let work = |i: usize| {
            order.lock().unwrap().push(i);
            Ok(())
        };
        LocalExecutor { jobs: 1 }.execute(&deps, &rank, &work, &AtomicBool::new(false));
        assert_eq!(*order.lock().unwrap(), vec![0, 4, 5, 1, 2, 3, 6]);
        // Equal ranks keep plan order.
        order.lock().unwrap().clear();
        LocalExecutor { jobs: 1 }.execute(&deps, &[0; 7], &work, &AtomicBool::new(false));
        assert_eq!(*order.lock().unwrap(), vec![0, 1, 2, 3, 4, 5, 6]);
        // Ties of the chain go to the task with more work of its own; a longer chain still
        // goes first whatever its own work.
        let tied = tie_broken(&rank, &[1, 20, 120, 60, 5, 1, 1]);
        order.lock().unwrap().clear();
        LocalExecutor { jobs: 1 }.execute(&deps, &tied, &work, &AtomicBool::new(false));
        assert_eq!(*order.lock().unwrap(), vec![0, 4, 5, 2, 3, 1, 6]);
    }
}
