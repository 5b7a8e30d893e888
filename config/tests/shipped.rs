//! Every shipped agreement validates, from the built-in text and from the files on disk, and
//! the shipped formations are the ones the team needs, with sensible soccer in them.

use std::collections::BTreeSet;

use config::pitch::HALF_LENGTH;
use config::shipped::{agreements_dir, shipped_origin, shipped_text};
use config::{
    Agreement, BallReaction, SetPlayKind, Side, UnitKind, default_agreement_path, shipped,
};

fn all_shipped() -> Vec<Agreement> {
    shipped()
        .iter()
        .map(
            |(name, text)| match Agreement::from_str(text, &shipped_origin(name)) {
                Ok(a) => a,
                Err(e) => panic!("{name} is invalid:\n{e}"),
            },
        )
        .collect()
}

#[test]
fn every_built_in_agreement_validates() {
    assert!(shipped().len() >= 2, "the hot-swap test needs an A and a B");
    let agreements = all_shipped();
    let versions: BTreeSet<&str> = agreements.iter().map(Agreement::version).collect();
    assert_eq!(versions.len(), agreements.len(), "version ids are distinct");
    let hashes: BTreeSet<_> = agreements.iter().map(Agreement::hash).collect();
    assert_eq!(hashes.len(), agreements.len(), "contents are distinct");
}

#[test]
fn every_file_in_the_agreements_folder_validates_and_is_built_in() {
    let mut seen = 0;
    let entries =
        std::fs::read_dir(agreements_dir()).map(|rd| rd.filter_map(Result::ok).collect::<Vec<_>>());
    for entry in entries.unwrap_or_default() {
        let path = entry.path();
        if path.extension().and_then(|e| e.to_str()) != Some("toml") {
            continue;
        }
        seen += 1;
        if let Err(e) = Agreement::load(&path) {
            panic!("{} is invalid:\n{e}", path.display());
        }
        let name = path
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or_default();
        let on_disk = std::fs::read_to_string(&path).unwrap_or_default();
        assert_eq!(
            shipped_text(name),
            Some(on_disk.as_str()),
            "{name} is in shipped()"
        );
    }
    assert_eq!(
        seen,
        shipped().len(),
        "every shipped agreement has its file and vice versa"
    );
}

#[test]
fn the_default_is_442_with_every_formation_and_the_late_game_rule() {
    let a = Agreement::default_shipped();
    assert_eq!(a.initial_formation().name, "4-4-2");
    assert!(default_agreement_path().ends_with("config/agreements/default.toml"));
    assert_eq!(
        Agreement::load(default_agreement_path()).map(|d| d.hash()),
        Ok(a.hash())
    );
    for name in [
        "8-2-0", "5-3-2", "4-4-2", "4-3-3", "3-5-2", "3-4-3", "2-4-4",
    ] {
        assert!(a.formation(name).is_some(), "default has {name}");
    }
    assert_eq!(a.evaluate_switch_rule(999, -1), "2-4-4", "losing by 1 late");
    assert_eq!(a.evaluate_switch_rule(500, -3), "2-4-4");
    assert_eq!(a.evaluate_switch_rule(999, 2), "5-3-2", "winning by 2 late");
    assert_eq!(
        a.evaluate_switch_rule(999, 1),
        "4-4-2",
        "winning by 1 with 999 left: no case"
    );
    assert_eq!(a.evaluate_switch_rule(6000, 0), "4-4-2", "kick-off");
    assert_eq!(a.evaluate_switch_rule(2000, -2), "3-4-3");
    assert_eq!(a.formation_for(100, 1).name, "8-2-0");
}

#[test]
fn the_attacking_agreement_starts_in_343() {
    let a = match Agreement::shipped("attacking") {
        Some(Ok(a)) => a,
        other => panic!("{other:?}"),
    };
    assert_eq!(a.initial_formation().name, "3-4-3");
    assert_eq!(a.evaluate_switch_rule(1999, -1), "2-4-4");
    assert!(Agreement::shipped("no-such-agreement").is_none());
}

#[test]
fn shipped_formations_are_sensible_soccer() {
    for a in all_shipped() {
        for f in a.formations() {
            let [d, m, fw] = f
                .line_counts()
                .unwrap_or_else(|| panic!("{} is in D-M-F notation", f.name));
            let goalie = f.position(1).map(|p| (p.role.as_str(), p.home));
            assert_eq!(
                goalie,
                Some(("goalie", config::Point::new(-50.0, 0.0))),
                "{}",
                f.name
            );
            // Lines go back to front, and the team is compact with the ball at the centre.
            let mean_x = |kind| {
                let xs: Vec<f64> = f
                    .members_of(kind)
                    .iter()
                    .filter_map(|&n| f.position(n))
                    .map(|p| p.home.x)
                    .collect();
                xs.iter().sum::<f64>() / xs.len().max(1) as f64
            };
            assert!(
                mean_x(UnitKind::Defenders) < mean_x(UnitKind::Midfielders),
                "{}",
                f.name
            );
            if fw > 0 {
                assert!(
                    mean_x(UnitKind::Midfielders) < mean_x(UnitKind::Forwards),
                    "{}",
                    f.name
                );
            }
            assert_eq!(f.members_of(UnitKind::Defenders).len(), d);
            assert_eq!(f.members_of(UnitKind::Midfielders).len(), m);
            assert_eq!(f.members_of(UnitKind::Forwards).len(), fw);
            for (n, p) in f.numbered() {
                // Every home is in our half, so the formation is also a legal kick-off shape.
                assert!(p.home.x < 0.0, "{} {n} {}", f.name, p.role);
                let b = p.home_range.bounding_box();
                let (w, h) = (b.x[1] - b.x[0], b.y[1] - b.y[0]);
                // Home ranges are long along x: a flexible position follows play up and
                // down the field (forwards reach the opponents' box, the back line the
                // halfway line); across, a position keeps to its lane.
                assert!(
                    (5.0..=56.0).contains(&w) && (5.0..=30.0).contains(&h),
                    "{} {n}: {w} x {h}",
                    f.name
                );
                let mb = p.max_range.bounding_box();
                assert!(
                    mb.x[1] - mb.x[0] > w && mb.x[1] - mb.x[0] <= 2.0 * HALF_LENGTH,
                    "{} {n}",
                    f.name
                );
                // Left-side roles are at y < 0 (rcssserver's y points down the monitor).
                if p.role.starts_with("left") {
                    assert!(p.home.y < 0.0, "{} {}", f.name, p.role);
                }
                if p.role.starts_with("right") {
                    assert!(p.home.y > 0.0, "{} {}", f.name, p.role);
                }
            }
            // Every unit has a captain, and it is a member.
            for u in &f.units {
                let captain = f.captain_of(u.kind);
                assert!(
                    captain.is_some_and(|c| f.members_of(u.kind).contains(&c)),
                    "{} {}",
                    f.name,
                    u.kind
                );
            }
            assert!(
                f.position(1)
                    .is_some_and(|g| g.ball_reaction == BallReaction::Chase)
            );
        }
    }
}

#[test]
fn shipped_set_plays_put_the_kicker_at_the_ball() {
    for a in all_shipped() {
        for kind in SetPlayKind::ALL {
            for ball in [
                config::Point::new(40.0, -34.0),
                config::Point::new(-20.0, 34.0),
            ] {
                let ball = if kind == SetPlayKind::KickOff {
                    config::Point::CENTRE
                } else {
                    ball
                };
                let play = a.set_play(kind, Side::Ours, ball);
                let kicker = play.roles.iter().find(|r| r.name == "kicker");
                let kicker =
                    kicker.unwrap_or_else(|| panic!("{} {kind} has a kicker", a.version()));
                assert!(
                    kicker.location.distance(ball) < 1.0,
                    "{kind}: kicker at {}",
                    kicker.location
                );
            }
        }
    }
}
