//! The effects' steps: from the last frame's time to this one's (and the
//! prewarm of an effect that starts), each a spawn, an initialize and an
//! update dispatch, with the frame uniforms and emitter sources they read.

use super::EffectsPass;
use super::parts::*;

impl EffectsPass {
    /// Runs the steps up to the frame's time (and the prewarm of effects
    /// that start), submitting as it goes. The effects' steps run in the
    /// order of their times (an effect before the ones after it in the list
    /// at equal times), so an effect spawning on another's events reads the
    /// events of the same step.
    pub(crate) fn prepare(&self, gpu: &Gpu, ctx: &FrameContext) -> Result<(), RenderError> {
        if self.effects.is_empty() {
            return Ok(());
        }
        let t = ctx.state.time as f64;
        let mut sims = Vec::with_capacity(self.effects.len());
        for e in &self.effects {
            sims.push(e.sim.lock().map_err(|_| RenderError::Gpu {
                what: "an effect",
                message: "a previous frame failed while simulating it".into(),
            })?);
        }
        let dt = |e: &Effect| 1.0 / e.interface.step_hz.max(1) as f64;
        // one effect starting again starts them all: events couple them
        // and so does a change of rain detail (another box of particles)
        let full = ctx.state.full_rain_detail;
        let continuous = ctx.state.continuous;
        let restart = sims.iter().any(|s| {
            !s.started
                || t < s.last_time - 1e-9
                || (t - s.last_time > MAX_GAP_S && !continuous)
                || s.full != full
        });
        let mut enc = gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("effect steps"),
            });
        let mut encoded = false;
        // drops landing on the ripples, where the water runs them
        let feed = ctx.landing_feed;
        let feeds = |e: &Effect| feed.is_some() && e.landing.is_some();
        if self.effects.iter().any(feeds) {
            self.landings.encode_start(&mut enc);
            encoded = true;
        }
        let mut landing_bytes: Vec<Vec<u8>> = vec![Vec::new(); self.effects.len()];
        if restart {
            for (e, sim) in self.effects.iter().zip(sims.iter_mut()) {
                let mut steps = (self.start_ms(e) as f64 / 1000.0 / dt(e)).ceil();
                if e.interface.prewarm == "steady" {
                    // its first step fills the ring
                    steps = steps.max(1.0);
                }
                sim.epoch = t - steps * dt(e);
                sim.steps = 0;
                sim.started = true;
                sim.full = full;
                for b in [
                    &e.particles,
                    &e.state,
                    &e.indirect,
                    &e.dispatch,
                    &e.groups,
                    &e.events,
                ] {
                    enc.clear_buffer(b, 0, None);
                }
            }
            encoded = true;
        }
        if continuous && !restart {
            // carried on: the step clock moved up to the frame, so that
            // only its last few steps run
            for (e, sim) in self.effects.iter().zip(sims.iter_mut()) {
                let behind = ((t - sim.epoch) / dt(e)).floor() - sim.steps as f64;
                let skip = behind - crate::frame::CONTINUOUS_STEPS as f64;
                if skip > 0.0 {
                    sim.epoch += skip * dt(e);
                }
            }
        }
        let targets: Vec<u64> = self
            .effects
            .iter()
            .zip(sims.iter_mut())
            .map(|(e, sim)| {
                sim.last_time = t;
                // a frame time is an f32: a time on the step grid may come
                // a rounding error short of it
                let slack = 1e-6 + 2.0 * t.abs() * f32::EPSILON as f64 / dt(e);
                ((t - sim.epoch) / dt(e) + slack).floor().max(0.0) as u64
            })
            .collect();
        let n = self.effects.len();
        // the wheels at each step time, for every wheel effect of the step
        // (the water under them costs a graph evaluation per wheel)
        let mut wheels = BTreeMap::new();
        let mut pending = vec![0usize; n];
        let mut bytes: Vec<Vec<u8>> = vec![Vec::new(); n];
        loop {
            let next = (0..n)
                .filter(|&i| sims[i].steps < targets[i])
                .min_by(|&a, &b| {
                    let at = |i: usize| sims[i].epoch + sims[i].steps as f64 * dt(&self.effects[i]);
                    at(a).total_cmp(&at(b)).then(a.cmp(&b))
                });
            let Some(i) = next else { break };
            let e = &self.effects[i];
            let step = sims[i].steps;
            let step_time = sims[i].epoch + step as f64 * dt(e);
            let steady = if step == 0 && e.interface.prewarm == "steady" {
                e.interface.prewarm_ms as f32 / 1000.0
            } else {
                0.0
            };
            let u = self.frame_uniform(
                ctx,
                StepAt {
                    time: step_time,
                    dt: dt(e),
                    offset: 0.0,
                    step,
                    seed: sims[i].seed,
                    steady,
                },
                &e.interface.emitter,
                &mut wheels,
            );
            bytes[i].resize(pending[i] * SLOT as usize, 0);
            bytes[i].extend_from_slice(bytemuck::bytes_of(&u));
            let land = match (&feed, feeds(e)) {
                (Some(feed), true) => feed.step(step_time + dt(e)).map(|u| {
                    let b = &mut landing_bytes[i];
                    b.resize(
                        pending[i] * crate::resources::landings::STEP_SLOT as usize,
                        0,
                    );
                    b.extend_from_slice(bytemuck::bytes_of(&u));
                    pending[i] as u32
                }),
                _ => None,
            };
            self.encode_step(&mut enc, e, pending[i] as u32 * SLOT as u32, land);
            encoded = true;
            sims[i].steps += 1;
            pending[i] += 1;
            let done = (0..n).all(|j| sims[j].steps >= targets[j]);
            if pending[i] == STEPS_PER_SUBMIT || done {
                for (j, e) in self.effects.iter().enumerate() {
                    if pending[j] > 0 {
                        gpu.queue.write_buffer(&e.frames, 0, &bytes[j]);
                    }
                    if let Some((_, ring)) = &e.landing
                        && !landing_bytes[j].is_empty()
                    {
                        gpu.queue.write_buffer(ring, 0, &landing_bytes[j]);
                    }
                    pending[j] = 0;
                    bytes[j].clear();
                    landing_bytes[j].clear();
                }
                let batch = std::mem::replace(
                    &mut enc,
                    gpu.device.create_command_encoder(&Default::default()),
                );
                gpu.queue.submit([batch.finish()]);
                encoded = false;
                if !done {
                    // the rings are rewritten for the next batch
                    gpu.wait("simulating an effect")?;
                }
            }
        }
        if encoded {
            gpu.queue.submit([enc.finish()]);
        }
        // each effect's frame uniform (in the last slot): where the frame
        // lies between two steps
        for (e, sim) in self.effects.iter().zip(sims.iter()) {
            let last_step_time = sim.epoch + sim.steps as f64 * dt(e);
            let offset = (t - last_step_time).clamp(0.0, dt(e));
            // drawing reads no sources
            let u = self.frame_uniform(
                ctx,
                StepAt {
                    time: last_step_time,
                    dt: dt(e),
                    offset: offset as f32,
                    step: sim.steps,
                    seed: sim.seed,
                    steady: 0.0,
                },
                "none",
                &mut wheels,
            );
            gpu.queue.write_buffer(
                &e.frames,
                STEPS_PER_SUBMIT as u64 * SLOT,
                bytemuck::bytes_of(&u),
            );
        }
        Ok(())
    }

    /// One step of one effect: spawn, initialize (indirect), update, and
    /// the step's events where the effect raises them.
    fn encode_step(
        &self,
        enc: &mut wgpu::CommandEncoder,
        e: &Effect,
        offset: u32,
        land: Option<u32>,
    ) {
        let bind = |pass: &mut wgpu::ComputePass<'_>| {
            pass.set_bind_group(0, &e.frame_group, &[offset]);
            pass.set_bind_group(1, &e.params_group, &[]);
            pass.set_bind_group(2, &e.storage_group, &[]);
        };
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("effect spawn"),
                timestamp_writes: None,
            });
            bind(&mut pass);
            pass.set_pipeline(&e.spawn);
            pass.dispatch_workgroups(1, 1, 1);
        }
        enc.copy_buffer_to_buffer(&e.state, fx::STATE_DISPATCH_OFFSET, &e.dispatch, 0, 32);
        let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("effect step"),
            timestamp_writes: None,
        });
        bind(&mut pass);
        pass.set_pipeline(&e.initialize);
        pass.dispatch_workgroups_indirect(&e.dispatch, 0);
        // drops on the glass that touch merge before the update: the grid
        // cleared, then its owners, each drop's pick, the gifts, the sums
        if let Some(l) = &e.lens {
            for (i, p) in l.merge.iter().enumerate() {
                pass.set_pipeline(p);
                if i == 0 {
                    pass.dispatch_workgroups(fx::LENS_GRID * fx::LENS_GRID / fx::WORKGROUP, 1, 1);
                } else {
                    pass.dispatch_workgroups_indirect(&e.dispatch, 16);
                }
            }
        }
        pass.set_pipeline(&e.update);
        pass.dispatch_workgroups_indirect(&e.dispatch, 16);
        if e.gather_events || land.is_some() {
            pass.set_pipeline(&e.event_scan);
            pass.dispatch_workgroups(1, 1, 1);
            // over the slots update ran over
            pass.set_pipeline(&e.event_compact);
            pass.dispatch_workgroups_indirect(&e.dispatch, 16);
        }
        if let (Some(slot), Some((group, _))) = (land, &e.landing) {
            self.landings.encode_append(&mut pass, group, slot);
        }
    }

    /// How long before the first frame an effect starts, ms: its prewarm,
    /// simulated; for a steady start, the longest prewarm of the effects
    /// spawning on its events (they start on its steady state), its
    /// first step (at least one) filling the ring.
    fn start_ms(&self, e: &Effect) -> u32 {
        if e.interface.prewarm != "steady" {
            return e.interface.prewarm_ms;
        }
        self.effects
            .iter()
            .filter(|o| o.interface.events_of.as_deref() == Some(e.name.as_str()))
            .map(|o| self.start_ms(o))
            .max()
            .unwrap_or(0)
    }

    fn frame_uniform(
        &self,
        ctx: &FrameContext,
        at: StepAt,
        emitter: &str,
        wheel_cache: &mut BTreeMap<u64, Vec<SourceRecord>>,
    ) -> EffectFrameUniform {
        let f = ctx.state;
        let l: &LightingUniform = ctx.lighting;
        let (w, h) = (ctx.targets.width, ctx.targets.height);
        let cam = f.camera;
        let fwd = cam.target - cam.position;
        let fwd = glam::Vec3::new(fwd.x, 0.0, fwd.z)
            .try_normalize()
            .unwrap_or(glam::Vec3::Z);
        let right = fwd.cross(glam::Vec3::Y).normalize();
        let mut u = EffectFrameUniform::zeroed();
        u.view_proj = ctx.frame.view_proj;
        u.inverse_view_proj = ctx.lighting.inv_view_proj;
        u.camera_pos = [cam.position.x, cam.position.y, cam.position.z, f.exposure];
        u.camera_forward = [fwd.x, fwd.y, fwd.z, (cam.fov_y.to_radians() * 0.5).tan()];
        u.camera_right = [right.x, right.y, right.z, h as f32];
        u.camera_velocity = [
            f.camera_velocity.x,
            f.camera_velocity.y,
            f.camera_velocity.z,
            w as f32,
        ];
        let StepAt {
            time: step_time,
            dt,
            offset,
            step,
            seed,
            steady,
        } = at;
        u.time = [step_time as f32, dt as f32, offset, steady];
        let block = f.weather_block();
        u.weather = block.packed(l.sky[1], [0.0, 0.0]).0;
        u.rain = block.packed(0.0, [0.0, 0.0]).2;
        u.rain[2] = f32::from(u8::from(f.full_rain_detail));
        // the cars nearest the camera, in the order of the scene (a
        // source keeps its index from step to step)
        let host = self.host_cars.lock().ok().and_then(|h| h.clone());
        let mut states: Vec<_> = match host {
            // a host's cars, moved on to the step's time
            Some((at, cars)) => cars
                .into_iter()
                .map(|mut c| {
                    let d = c.velocity * (step_time as f32 - at);
                    c.position += d;
                    for w in &mut c.wheels {
                        w.contact += d;
                    }
                    c
                })
                .collect(),
            None => self
                .cars
                .iter()
                .map(|c| {
                    c.with_speed(f.car_speed_kmh)
                        .at(step_time as f32, f.water_film_mm)
                })
                .collect(),
        };
        states.sort_by(|a, b| {
            a.position
                .distance_squared(cam.position)
                .total_cmp(&b.position.distance_squared(cam.position))
        });
        states.truncate(fx::MAX_CARS);
        states.sort_by_key(|c| c.id);
        let cars: Vec<[f32; 4]> = states
            .iter()
            .map(|c| {
                // where, which way (radians from +z towards +x), how high
                let heading = c.forward.x.atan2(c.forward.z);
                [c.position.x, c.position.z, heading, c.position.y]
            })
            .collect();
        u.surface = [
            f.extinction,
            f.water_film_mm,
            f.texture_water_mm,
            f.puddle_depth_mm,
        ];
        match emitter {
            "wheels" => {
                let wheels = wheel_cache.entry(step_time.to_bits()).or_insert_with(|| {
                    wheel_sources(&states, f, |at| ctx.wheel_water.puddle(f, ctx.water, at))
                });
                u.sources[0] = wheels.len() as u32;
                u.wheels[..wheels.len()].copy_from_slice(wheels);
            }
            "lights" if f.night => {
                let mut lights = self.lights.clone();
                for c in &states {
                    crate::scene::traffic::lights_of(c, &mut lights);
                }
                lights.sort_by(|a, b| {
                    a.position
                        .distance_squared(cam.position)
                        .total_cmp(&b.position.distance_squared(cam.position))
                });
                let glows: Vec<SourceRecord> = lights
                    .iter()
                    .take(fx::MAX_SOURCES)
                    .enumerate()
                    .map(|(i, l)| light_source(l, i))
                    .collect();
                u.sources[1] = glows.len() as u32;
                u.glows[..glows.len()].copy_from_slice(&glows);
            }
            _ => {}
        }
        u.wind = block.packed(0.0, [l.params[0], cars.len() as f32]).1;
        let mean = |i: usize| {
            (l.ambient_up[i] + l.ambient_horizon[i] * 2.0 + l.ambient_ground[i]) * 0.25 * l.sky[3]
        };
        u.ambient = [mean(0), mean(1), mean(2), 0.0];
        u.counters = [(step as u32).wrapping_add(seed), 0, 0, 0];
        u.lights_pos = l.lights_pos;
        u.lights_color = l.lights_color;
        u.lights_dir = l.lights_dir;
        for (i, c) in cars.iter().enumerate() {
            u.cars[i] = *c;
        }
        u
    }
}

/// The wheels of the cars as sources: contact, velocity, travel direction,
/// tyre, the outward side, and the water under each (held in the texture,
/// the film above it, the puddle of the surface's graph there: `puddle_at`,
/// 0 to 1 of the frame's puddle depth).
fn wheel_sources(
    cars: &[crate::scene::traffic::CarState],
    f: &crate::frame::FrameState,
    puddle_at: impl Fn(glam::Vec3) -> f32,
) -> Vec<SourceRecord> {
    let mut out = Vec::new();
    for c in cars {
        let forward = c.forward;
        let right = glam::Vec3::new(forward.z, 0.0, -forward.x);
        for w in &c.wheels {
            if out.len() == fx::MAX_SOURCES {
                return out;
            }
            let side = right * (w.contact - c.position).dot(right).signum();
            let puddle = puddle_at(w.contact) * f.puddle_depth_mm;
            let film = w.water_film_mm.max(0.0);
            let texture = f.texture_water_mm.max(0.0);
            let index = out.len() as f32;
            out.push(SourceRecord {
                position: [
                    w.contact.x,
                    w.contact.y,
                    w.contact.z,
                    crate::scene::traffic::WHEEL_RADIUS,
                ],
                velocity: [
                    w.velocity.x,
                    w.velocity.y,
                    w.velocity.z,
                    w.velocity.length(),
                ],
                direction: [
                    forward.x,
                    forward.y,
                    forward.z,
                    crate::scene::traffic::TYRE_WIDTH,
                ],
                outward: [side.x, side.y, side.z, index],
                water: [texture + film + puddle, puddle, film, texture],
                light: [0.0, 0.0, 0.0, -2.0],
            });
        }
    }
    out
}

/// A light as a source: where, its spot, its intensity.
fn light_source(l: &crate::scene::Light, index: usize) -> SourceRecord {
    let (axis, cone) = l.spot.map_or((glam::Vec3::ZERO, -2.0), |(d, c)| (d, c));
    SourceRecord {
        position: [l.position.x, l.position.y, l.position.z, 0.0],
        velocity: [0.0; 4],
        direction: [axis.x, axis.y, axis.z, 0.0],
        outward: [0.0, 0.0, 0.0, index as f32],
        water: [0.0; 4],
        light: [l.color.x, l.color.y, l.color.z, cone],
    }
}
