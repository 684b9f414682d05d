//! Execution of events. A collision applies the collision rule at contact (elastic for a
//! pair guarded by the TC model, or while a lattice start melts) and adds its impulse and
//! energy loss to the window being measured; a cell crossing files the particle in its new
//! cell, wrapping it through the sheared boundary with the jump of its x-velocity; the main
//! loop takes the earliest of the queue's next event and the next Lees–Edwards window shift.
//! A watchdog reports inelastic collapse when events pile up while the clock stalls.

use super::cells::Visit;
use super::{Edmd, Event, EventQueue};

use crate::collision::EnskogCollision;
use crate::dim::{Dim, Dimension, VecD, Vector};
use crate::error::{Error, Result};
use crate::observe::{CollisionRecord, Observer};
use crate::run::StopFlag;
use crate::shear::ShearState;
use crate::solver::{EventKind, EventRecord, Solver};

/// When a run stage ends.
#[derive(Debug, Clone, Copy)]
pub(super) enum Target {
    Collisions(u64),
    Time(f64),
}

impl<const D: usize, K, S, Q> Edmd<D, K, S, Q>
where
    Dim<D>: Dimension,
    K: EnskogCollision,
    S: ShearState<D>,
    Q: EventQueue,
{
    pub(super) fn purge_if_needed(&mut self) {
        if self.queue.keeps_every_event() && self.queue.len() > self.compact_limit {
            let stamps = &self.stamps;
            self.queue.retain(&mut |e: &Event| {
                e.owner_stamp == stamps[e.owner as usize]
                    && e.partner().is_none_or(|p| e.other_stamp == stamps[p])
            });
            self.compact_limit = (2 * self.queue.len()).max(8 * self.state.len() + 1024);
        }
    }

    fn watchdog(&mut self) -> Result<()> {
        // About ten events per particle: normal dynamics advances the clock by several mean
        // free times over such a window, while a collapsing cluster advances it by far less
        // than the threshold below, so the check stays free of false alarms and still fires
        // well before a short run could end on a stalled clock.
        let n = self.state.len() as u64;
        let window = 10 * n + 1_000;
        if self.counts.processed - self.watch_events >= window {
            let elapsed = self.time - self.watch_time;
            let temperature = self.temperature().max(f64::MIN_POSITIVE);
            let scale = self.time_scale * (self.config.temperature / temperature).sqrt();
            if elapsed < 1e-4 * scale {
                return Err(Error::InelasticCollapse {
                    events: self.counts.processed - self.watch_events,
                    window: elapsed,
                });
            }
            self.watch_events = self.counts.processed;
            self.watch_time = self.time;
        }
        Ok(())
    }

    /// Executes the crossing of particle k through `face`.
    fn cross(&mut self, k: usize, axis: usize, positive: bool) -> EventKind {
        let mut c = self.grid.coords_of(k);
        let n = self.grid.n[axis];
        let dir: i64 = if positive { 1 } else { -1 };
        let at_edge = if positive {
            c[axis] == n - 1
        } else {
            c[axis] == 0
        };
        if S::SHEARED && axis == 1 && at_edge {
            // Lees–Edwards wrap: position, x-velocity and x-cell change.
            self.advance(k);
            let delta = self.offset_at(self.time);
            let sign = dir as f64;
            let (lx, ly) = (self.length[0], self.length[1]);
            let mut st = self.state[k];
            st.r[1] -= sign * ly;
            st.r[0] -= sign * delta;
            st.v[0] -= sign * self.le.velocity;
            let x = st.r[0].rem_euclid(lx);
            st.r[0] = if x >= lx { 0.0 } else { x };
            self.state[k] = st;
            c[1] = if positive { 0 } else { n - 1 };
            c[0] = if self.grid.sliding {
                self.column_in_row(st.r[0], c[1], self.time)
            } else {
                self.grid.locate(st.r)[0]
            };
            let cell = self.grid.index(c);
            self.grid.relocate(k, cell);
            self.stamps[k] += 1;
            self.predict_all(k);
            self.counts.boundary_crossings += 1;
            return EventKind::BoundaryCrossing { k };
        }
        if self.grid.sliding && axis < 2 {
            let visit = if axis == 0 {
                let nx = self.grid.n[0];
                c[0] = if positive {
                    (c[0] + 1) % nx
                } else {
                    (c[0] + nx - 1) % nx
                };
                let lx = self.length[0];
                let x = &mut self.state[k].r[0];
                if !(0.0..lx).contains(x) {
                    *x = x.rem_euclid(lx);
                }
                Visit::Layer(0, dir)
            } else {
                let old_col = c[0] as i64;
                c[1] = if positive { c[1] + 1 } else { c[1] - 1 };
                let s = self.state[k];
                let x = s.r[0] + s.v[0] * (self.time - s.t);
                c[0] = self.column_in_row(x, c[1], self.time);
                Visit::RowChange { dir, old_col }
            };
            let cell = self.grid.index(c);
            self.grid.relocate(k, cell);
            self.schedule_crossing(k);
            self.scan_into_queue(k, visit);
            self.counts.cell_crossings += 1;
            return EventKind::CellCrossing { k };
        }
        if at_edge {
            let shift = self.length[axis];
            let st = &mut self.state[k];
            if positive {
                c[axis] = 0;
                st.r[axis] -= shift;
            } else {
                c[axis] = n - 1;
                st.r[axis] += shift;
            }
        } else if positive {
            c[axis] += 1;
        } else {
            c[axis] -= 1;
        }
        let cell = self.grid.index(c);
        self.grid.relocate(k, cell);
        self.schedule_crossing(k);
        self.scan_into_queue(k, Visit::Layer(axis, dir));
        self.counts.cell_crossings += 1;
        EventKind::CellCrossing { k }
    }

    /// Executes a predicted collision of k and l at the current time; `None` when round-off
    /// left the pair no longer approaching (both are then predicted again).
    fn collide<O: Observer<D> + ?Sized>(
        &mut self,
        k: usize,
        l: usize,
        observer: &mut O,
    ) -> Result<Option<EventRecord<D>>> {
        self.advance(k);
        self.advance(l);
        let now = self.time;
        let (dr, w) = self.minimum_image(self.state[k].r - self.state[l].r, now);
        let dist = dr.length();
        let n = dr * (-1.0 / dist);
        let vk = self.state[k].v;
        let mut vl = self.state[l].v;
        vl[0] += w;
        let gn = n.dot(vk - vl);
        if gn.is_nan() || gn <= 0.0 {
            // Round-off: not approaching any more. Treat as a velocity change so that every
            // pending event of the pair is re-predicted.
            self.counts.null_collisions += 1;
            self.stamps[k] += 1;
            self.stamps[l] += 1;
            self.predict_all(k);
            self.predict_all(l);
            return Ok(None);
        }
        let (si, sj) = (
            self.state[k].species as usize,
            self.state[l].species as usize,
        );
        let pair = *self.pairs.pair(si, sj);
        let guard = self.config.collapse_guard.is_some();
        let guarded = match self.config.collapse_guard {
            Some(tc) => now - self.last_collision[k] < tc || now - self.last_collision[l] < tc,
            None => false,
        };
        if guarded && !self.rule.is_elastic(&pair) {
            self.counts.guarded += 1;
            // Counted only on the guard's path, so that unguarded runs pay nothing for it.
            let tenth = 0.1 * self.config.collapse_guard.unwrap_or(0.0);
            let since = (now - self.last_collision[k]).min(now - self.last_collision[l]);
            if since < tenth {
                self.counts.guarded_at_tenth += 1;
            }
        }
        // The guard and the melting of a lattice start wrap the rule: its own elastic
        // counterpart, whatever its restitution law.
        let mut tangential = VecD::<D>::ZERO;
        let out = if K::SPIN {
            let spins = [self.spins[k], self.spins[l]];
            let rough = if self.force_elastic || guarded {
                self.rule.collide_elastic_with_spin::<D>(
                    &pair,
                    vk,
                    vl,
                    spins,
                    n,
                    gn,
                    VecD::<D>::ZERO,
                )
            } else {
                self.rule
                    .collide_with_spin::<D>(&pair, vk, vl, spins, n, gn, VecD::<D>::ZERO)
            };
            [self.spins[k], self.spins[l]] = rough.spins;
            tangential = rough.tangential_impulse;
            if self.measuring {
                let spin = &mut self.window.spin;
                spin.change(si, spins[0], rough.spins[0], now);
                spin.change(sj, spins[1], rough.spins[1], now);
            }
            rough.outcome
        } else if self.force_elastic || guarded {
            self.rule.collide_elastic::<D>(&pair, vk, vl, n, gn)
        } else {
            self.rule.collide::<D>(&pair, vk, vl, n, gn)
        };
        if !(out.v1.is_finite() && out.v2.is_finite()) {
            return Err(Error::NonFinite {
                quantity: "post-collision velocity",
                time: now,
            });
        }
        self.state[k].v = out.v1;
        let mut v2 = out.v2;
        v2[0] -= w;
        self.state[l].v = v2;
        self.stamps[k] += 1;
        self.stamps[l] += 1;
        if guard {
            self.last_collision[k] = now;
            self.last_collision[l] = now;
        }
        self.counts.collisions += 1;
        let s = self.pairs.species();
        self.pair_counts[si * s + sj] += 1;
        if si != sj {
            self.pair_counts[sj * s + si] += 1;
        }
        if self.measuring {
            self.window
                .collisional
                .add_outer(1.0, dr, n * (-out.normal_impulse));
            if K::SPIN {
                self.window.tangential.add_outer(-1.0, dr, tangential);
            }
            self.window.loss += out.energy_loss;
            self.window.collisions += 1;
            if observer.wants_collisions() {
                observer.collision(&CollisionRecord {
                    time: now,
                    k: self.id(k),
                    l: self.id(l),
                    species_k: si,
                    species_l: sj,
                    normal: n,
                    normal_speed: gn,
                    impulse: out.normal_impulse,
                    energy_loss: out.energy_loss,
                });
            }
        }
        self.predict_all(k);
        self.predict_all(l);
        self.purge_if_needed();
        Ok(Some(EventRecord {
            time: now,
            kind: EventKind::Collision {
                k: self.id(k),
                l: self.id(l),
            },
            normal: n,
        }))
    }

    /// Executes the next event before `until`; `None` when the clock reached `until` first.
    pub(super) fn execute_next<O: Observer<D> + ?Sized>(
        &mut self,
        until: f64,
        observer: &mut O,
    ) -> Result<Option<EventRecord<D>>> {
        self.snapshot.take();
        if self.counts.collisions >= self.next_reorder {
            self.reorder();
        }
        loop {
            self.queue.settle();
            let tq = self.queue.peek_time();
            let ts = if S::SHEARED {
                self.le.next
            } else {
                f64::INFINITY
            };
            let next = tq.min(ts);
            if until < next {
                self.time = until.max(self.time);
                return Ok(None);
            }
            if next.is_nan() {
                return Err(Error::NonFinite {
                    quantity: "event time",
                    time: self.time,
                });
            }
            if next == f64::INFINITY {
                return Err(Error::NonFinite {
                    quantity: "next event time (nothing moves)",
                    time: self.time,
                });
            }
            self.watchdog()?;
            if ts <= tq {
                self.time = ts.max(self.time);
                self.shift_window();
                return Ok(Some(EventRecord {
                    time: self.time,
                    kind: EventKind::Bookkeeping,
                    normal: VecD::<D>::ZERO,
                }));
            }
            let Some(event) = self.queue.pop() else {
                continue;
            };
            self.counts.processed += 1;
            let k = event.owner as usize;
            if event.owner_stamp != self.stamps[k] {
                self.counts.stale += 1;
                continue;
            }
            self.time = event.time.max(self.time);
            if let Some((axis, positive)) = event.face() {
                if axis >= D {
                    self.renew_list(k);
                    return Ok(Some(EventRecord {
                        time: self.time,
                        kind: EventKind::Bookkeeping,
                        normal: VecD::<D>::ZERO,
                    }));
                }
                let kind = self.cross(k, axis, positive);
                return Ok(Some(EventRecord {
                    time: self.time,
                    kind: self.exported(kind),
                    normal: VecD::<D>::ZERO,
                }));
            }
            let l = event.other as usize;
            if event.other_stamp != self.stamps[l] {
                self.counts.stale += 1;
                if !self.queue.keeps_every_event() {
                    self.scan_into_queue(k, Visit::All);
                }
                continue;
            }
            if let Some(record) = self.collide(k, l, observer)? {
                return Ok(Some(record));
            }
        }
    }

    /// Runs until `target`; returns true when the stop flag ended it early.
    pub(super) fn advance_until<O: Observer<D> + ?Sized>(
        &mut self,
        target: Target,
        stop: Option<&StopFlag>,
        observer: &mut O,
    ) -> Result<bool> {
        let mut since_check = 0u32;
        loop {
            let until = match target {
                Target::Collisions(c) => {
                    if self.counts.collisions >= c {
                        return Ok(false);
                    }
                    f64::INFINITY
                }
                Target::Time(t) => {
                    if self.time >= t {
                        return Ok(false);
                    }
                    t
                }
            };
            if self.execute_next(until, observer)?.is_none() {
                return Ok(false);
            }
            since_check += 1;
            if since_check >= 4096 {
                since_check = 0;
                if stop.is_some_and(|s| s.is_stopped()) {
                    return Ok(true);
                }
            }
        }
    }
}
