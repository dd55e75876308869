//! Gait switching: the switch rule keeps the contact state continuous, and the scheduler's
//! switch list agrees with brute-force sampling of its contact state.

use gaitlab::gait::{
    horizon_schedule, next_switches, AnchoredGait, ContactMode, ContactTimeline, Gait,
    GaitScheduler,
};

fn walk() -> Gait {
    Gait::new("walk", 0.5, 0.6, vec![0.0, 0.5], 0.05).unwrap()
}
fn run() -> Gait {
    Gait::new("run", 0.4, 0.4, vec![0.0, 0.5], 0.05).unwrap()
}

/// Every contact change found by sampling at 0.2 ms must be a switch reported by the timeline
/// (and vice versa) within the sampling step.
fn assert_switches_match_sampling(tl: &GaitScheduler, t0: f64, t1: f64) {
    let dt = 2e-4;
    for foot in 0..tl.n_feet() {
        let mut sampled = Vec::new();
        let mut prev = tl.in_stance(foot, t0);
        let n = ((t1 - t0) / dt) as usize;
        for k in 1..=n {
            let t = t0 + k as f64 * dt;
            let s = tl.in_stance(foot, t);
            if s != prev {
                sampled.push((t, ContactMode::from_stance(s)));
            }
            prev = s;
        }
        let reported: Vec<_> = next_switches(tl, foot, t0, 200)
            .into_iter()
            .filter(|s| s.time <= t0 + n as f64 * dt - 1e-6)
            .collect();
        assert_eq!(
            sampled.len(),
            reported.len(),
            "foot {foot}: {sampled:?} vs {reported:?}"
        );
        for (a, b) in sampled.iter().zip(&reported) {
            assert!(
                (a.0 - b.time).abs() <= dt + 1e-9,
                "foot {foot}: {a:?} vs {b:?}"
            );
            assert_eq!(a.1, b.mode);
        }
    }
}

/// At the switch instant no foot changes mode unless the old gait has an event for it there.
fn assert_continuous_at_switch(old: &AnchoredGait, sched: &GaitScheduler, ts: f64) {
    for foot in 0..sched.n_feet() {
        let before = sched.in_stance(foot, ts - 1e-6);
        let after = sched.in_stance(foot, ts + 1e-6);
        let old_after = old.in_stance(foot, ts + 1e-6);
        assert_eq!(
            after, old_after,
            "foot {foot} at t_s={ts}: new gait disagrees with old"
        );
        if before != after {
            let ev = old.next_switch(foot, ts - 1e-6).unwrap();
            assert!(
                (ev.time - ts).abs() < 1e-6,
                "foot {foot} switched at t_s without an old event"
            );
        }
    }
}

#[test]
fn trot_to_jump_mid_swing_waits_for_full_support() {
    let mut s = GaitScheduler::new(Gait::trot(), 0.0, 0.0);
    let old = s.active(0.0).clone();
    // at t = 0.1 FR/RL are in swing (lifted at 0.05, touch down at 0.25)
    assert!(!s.in_stance(1, 0.1));
    let ts = s.request_switch(0.1, Gait::jump()).unwrap();
    assert!((ts - 0.25).abs() < 1e-9, "t_s = {ts}");
    assert_continuous_at_switch(&old, &s, ts);
    assert_eq!(s.gait_at(0.3).name, "jump");
    assert_eq!(s.gait_at(0.2).name, "trot");
    // jump stance 0.25..0.45, flight 0.45..0.75
    for f in 0..4 {
        assert!(s.in_stance(f, 0.44));
        assert!(!s.in_stance(f, 0.46));
        assert!(s.in_stance(f, 0.76));
    }
    assert_switches_match_sampling(&s, 0.0, 1.9913);
}

#[test]
fn jump_to_trot_in_flight_waits_for_landing_and_in_stance_is_immediate() {
    let mut s = GaitScheduler::new(Gait::jump(), 0.0, 0.0);
    let old = s.active(0.0).clone();
    let ts = s.request_switch(0.3, Gait::trot()).unwrap(); // flight 0.2..0.5
    assert!((ts - 0.5).abs() < 1e-9, "t_s = {ts}");
    assert_continuous_at_switch(&old, &s, ts);
    assert_switches_match_sampling(&s, 0.0, 1.9913);

    let mut s = GaitScheduler::new(Gait::jump(), 0.0, 0.0);
    let ts = s.request_switch(0.07, Gait::trot()).unwrap(); // in stance
    assert!((ts - 0.07).abs() < 1e-12);
    assert!((0..4).all(|f| s.in_stance(f, 0.071)));
}

#[test]
fn stand_switches() {
    let mut s = GaitScheduler::new(Gait::stand(4), 0.0, 0.0);
    let ts = s.request_switch(0.123, Gait::trot()).unwrap();
    assert!((ts - 0.123).abs() < 1e-12);
    assert_switches_match_sampling(&s, 0.0, 1.4913);
    let old = s.active(0.5).clone();
    let ts2 = s.request_switch(0.5, Gait::stand(4)).unwrap();
    assert!((0.5..0.75).contains(&ts2));
    assert_continuous_at_switch(&old, &s, ts2);
    assert!((0..4).all(|f| s.in_stance(f, ts2 + 1e-6) && s.in_stance(f, ts2 + 3.0)));
    assert!(next_switches(&s, 0, ts2, 3).is_empty());
}

#[test]
fn random_switches_are_continuous_for_quadruped_and_biped() {
    let mut seed: u64 = 12345;
    let mut rnd = move || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    for case in 0..40 {
        let (gaits, nf) = if case % 2 == 0 {
            (vec![Gait::trot(), Gait::jump(), Gait::stand(4)], 4)
        } else {
            // a run never has both feet down, so walk/run only (stand would force a touchdown)
            (vec![walk(), run()], 2)
        };
        let mut s = GaitScheduler::new(gaits[0].clone(), 0.0, rnd());
        let mut t = 0.0;
        for _ in 0..4 {
            t += 0.1 + rnd();
            let g = gaits[(rnd() * gaits.len() as f64) as usize % gaits.len()].clone();
            let old = s.active(t).clone();
            let ts = s.request_switch(t, g).unwrap();
            assert!(
                ts >= t - 1e-12 && ts <= t + 2.0 * old.gait.period,
                "case {case}: {t} -> {ts}"
            );
            assert_continuous_at_switch(&old, &s, ts);
            t = ts;
        }
        assert_eq!(s.n_feet(), nf);
        assert_switches_match_sampling(&s, 0.0, t + 1.0013);
    }
}

#[test]
fn walk_to_run_keeps_single_support() {
    let mut s = GaitScheduler::new(walk(), 0.0, 0.0);
    let old = s.active(0.0).clone();
    // walk: L stance [0, 0.3), R stance [0.25, 0.55): single support of L at 0.05..0.25
    let ts = s.request_switch(0.1, run()).unwrap();
    assert!((ts - 0.1).abs() < 1e-12, "t_s = {ts}");
    assert_continuous_at_switch(&old, &s, ts);
    assert!(s.in_stance(0, 0.11) && !s.in_stance(1, 0.11));
}

#[test]
fn foot_count_mismatch_is_an_error() {
    let mut s = GaitScheduler::new(Gait::trot(), 0.0, 0.0);
    assert!(s.request_switch(0.1, walk()).is_err());
}

#[test]
fn horizon_across_a_switch_uses_both_gaits() {
    let mut s = GaitScheduler::new(Gait::trot(), 0.0, 0.0);
    let ts = s.request_switch(0.1, Gait::jump()).unwrap();
    let h = horizon_schedule(&s, 0.0, 10, 0.05);
    for k in 0..10 {
        let tm = (k as f64 + 0.5) * 0.05;
        let n = h.n_stance(k);
        if tm > ts + 0.2 {
            assert_eq!(n, 0, "knot {k} should be jump flight");
        } else if tm > ts {
            assert_eq!(n, 4);
        }
    }
}
