//! Test DDS domain leases: ids handed out at once, to threads racing in one process and to a
//! second process, are all different, and a lease ends with the process that held it.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::collections::BTreeSet;
use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};

use lfd_ros::testing::domain_id;

/// The tests here lease ids one test at a time, so that each can say which ids are free.
static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// Run as a child by `a_lease_lasts_as_long_as_its_process`: leases two ids, prints them, and
/// holds them until its stdin closes.
#[test]
fn lease_holder() {
    if std::env::var_os("LFD_DOMAIN_LEASE_HOLDER").is_none() {
        return;
    }
    println!("LEASED {} {}", domain_id().unwrap(), domain_id().unwrap());
    let mut line = String::new();
    let _ = std::io::stdin().read_line(&mut line);
}

#[test]
fn racing_threads_get_different_ids() {
    let _one_at_a_time = ONE_AT_A_TIME.lock();
    let ids: Vec<u32> = std::thread::scope(|s| {
        let hs: Vec<_> = (0..8).map(|_| s.spawn(|| domain_id().unwrap())).collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let set: BTreeSet<u32> = ids.iter().copied().collect();
    assert_eq!(set.len(), 8, "{ids:?}");
    assert!(ids.iter().all(|id| (100..=232).contains(id)), "{ids:?}");
}

#[test]
fn a_lease_lasts_as_long_as_its_process() {
    let _one_at_a_time = ONE_AT_A_TIME.lock();
    let mut child = Command::new(std::env::current_exe().unwrap())
        .args(["lease_holder", "--exact", "--nocapture", "--test-threads=1"])
        .env("LFD_DOMAIN_LEASE_HOLDER", "1")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut out = BufReader::new(child.stdout.take().unwrap()).lines();
    let theirs: Vec<u32> = out
        .by_ref()
        .map(|l| l.unwrap())
        .find_map(|l| {
            l.split_once("LEASED ")
                .map(|(_, r)| r)
                .map(|r| r.split(' ').map(|x| x.parse().unwrap()).collect())
        })
        .unwrap();
    assert_eq!(theirs.len(), 2);
    let mine: Vec<u32> = (0..4).map(|_| domain_id().unwrap()).collect();
    assert!(
        mine.iter().all(|id| !theirs.contains(id)),
        "mine {mine:?}, the child's {theirs:?}"
    );
    // The child exits: its ids are free again, and the lowest free id is at most its first.
    drop(child.stdin.take());
    out.for_each(drop);
    assert!(child.wait().unwrap().success());
    let next = domain_id().unwrap();
    assert!(
        next <= theirs[0],
        "after the child {theirs:?} exited, the next lease is {next}"
    );
}
