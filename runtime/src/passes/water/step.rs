//! The steps of a frame: the simulations run from the last frame's time to
//! this one's, the waves' water mask, the wheels in the water, then the
//! maps the materials sample packed.

use super::*;

impl WaterPass {
    /// The waves' water mask over the grid at `origin`: the material's water
    /// depth (0..1) at [`MASK_SAMPLES`]² points, bilinear between them.
    fn depth_grid(
        &self,
        probe: Option<&crate::material::WaterProbe>,
        f: &crate::frame::FrameState,
        origin: [f32; 2],
        m: usize,
    ) -> Vec<f32> {
        let n = self.waves.cells() as usize;
        let Some(probe) = probe else {
            return vec![0.0; n * n];
        };
        let side = self.settings.waves.size_m;
        let at = |i: usize, j: usize| {
            let x = origin[0] + (i as f32 + 0.5) / m as f32 * side;
            let z = origin[1] + (j as f32 + 0.5) / m as f32 * side;
            probe.depth(&f.surface_at(glam::Vec3::new(x, 0.0, z)))
        };
        // each sample a graph evaluation on the CPU: in bands of rows, one
        // a thread (the same values in any split)
        let threads = std::thread::available_parallelism()
            .map_or(1, |n| n.get())
            .clamp(1, m.max(1));
        let rows = m.div_ceil(threads);
        let mut coarse = vec![0.0f32; m * m];
        std::thread::scope(|scope| {
            for (band, out) in coarse.chunks_mut(rows * m).enumerate() {
                let at = &at;
                scope.spawn(move || {
                    for (k, v) in out.iter_mut().enumerate() {
                        let k = band * rows * m + k;
                        *v = at(k % m, k / m);
                    }
                });
            }
        });
        let sample = |u: f32, v: f32| {
            let x = (u * m as f32 - 0.5).clamp(0.0, (m - 1) as f32);
            let y = (v * m as f32 - 0.5).clamp(0.0, (m - 1) as f32);
            let (x0, y0) = (x.floor() as usize, y.floor() as usize);
            let (x1, y1) = ((x0 + 1).min(m - 1), (y0 + 1).min(m - 1));
            let (tx, ty) = (x - x0 as f32, y - y0 as f32);
            let c = |i: usize, j: usize| coarse[j * m + i];
            let top = c(x0, y0) + (c(x1, y0) - c(x0, y0)) * tx;
            let bottom = c(x0, y1) + (c(x1, y1) - c(x0, y1)) * tx;
            top + (bottom - top) * ty
        };
        (0..n * n)
            .map(|k| {
                let (i, j) = (k % n, k / n);
                sample((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32)
            })
            .collect()
    }

    /// The wheels pushing the waves during absolute step `k`: each one's path
    /// since the step before, tyre half-width and push.
    fn wheels_at(
        &self,
        f: &crate::frame::FrameState,
        k: i64,
        origin: [f32; 2],
        depth: &[f32],
    ) -> Vec<[f32; 8]> {
        let g = &self.settings.waves;
        let dt = 1.0 / self.settings.step_hz as f64;
        let (t0, t1) = (((k - 1) as f64 * dt) as f32, (k as f64 * dt) as f32);
        let n = g.grid as i64;
        let mut out = Vec::new();
        for c in &self.cars {
            let c = c.with_speed(f.car_speed_kmh);
            let (before, now) = (c.at(t0, f.water_film_mm), c.at(t1, f.water_film_mm));
            for (a, b) in before.wheels.iter().zip(&now.wheels) {
                let cell = |v: f32, o: f32| ((v - o) / g.cell_m()).floor() as i64;
                let (x, y) = (cell(b.contact.x, origin[0]), cell(b.contact.z, origin[1]));
                if x < 0 || y < 0 || x >= n || y >= n {
                    continue;
                }
                let puddle = depth[(y * n + x) as usize];
                let water_mm = puddle * f.puddle_depth_mm + f.water_film_mm;
                let speed = b.velocity.length();
                let push = g.strength * WHEEL_PUSH * water_mm * (speed / 10.0).min(2.0);
                if puddle <= 0.0 || push <= 0.0 {
                    continue;
                }
                out.push([
                    a.contact.x,
                    a.contact.z,
                    b.contact.x,
                    b.contact.z,
                    0.12,
                    push,
                    0.0,
                    0.0,
                ]);
            }
        }
        out.truncate(MAX_WHEELS);
        out
    }

    /// Runs the steps up to the frame's time and packs the maps.
    pub(super) fn run(&self, gpu: &Gpu, ctx: &FrameContext) -> Result<(), RenderError> {
        let f = ctx.state;
        let on = self.running(f);
        // only the grids the material samples
        let used = ctx.material.samples_water.map(|u| u && on);
        let origin = waves_origin(&f.camera, self.settings.waves.size_m);
        self.write_frame(gpu, used, origin);
        if !used.contains(&true) {
            return Ok(());
        }
        let mut sim = self.sim.lock().map_err(|_| RenderError::Gpu {
            what: "the water simulations",
            message: "a previous frame failed while simulating them".into(),
        })?;
        let hz = self.settings.step_hz as f64;
        let t = f.time as f64;
        let mut enc = gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("water steps"),
            });
        let restart = sim.restarts(t, origin, used, f.continuous);
        if restart {
            sim.started = true;
            sim.epoch = restart_epoch(t, hz);
            sim.steps = 0;
            sim.origin = origin;
            sim.used = used;
            sim.mask_key = None;
            sim.stats = Default::default();
            sim.at_rest = [true, true];
            self.ripples.clear(&mut enc);
            self.waves.clear(&mut enc);
            self.landings.encode_restart(&mut enc);
        }
        sim.last_time = t;
        if used[1] {
            self.update_mask(gpu, ctx, &mut sim, origin);
        }
        // f32 frame times: a time on the step grid may come a rounding
        // error short of it
        let slack = 1e-6 + 2.0 * t.abs() * f32::EPSILON as f64 * hz;
        let mut target = ((t * hz + slack).floor() as i64 - sim.epoch).max(0) as u64;
        if f.continuous && !restart {
            // carried on: the step numbers moved up to the frame, so that
            // only its last few steps run
            let skip = target.saturating_sub(sim.steps + crate::frame::CONTINUOUS_STEPS);
            sim.epoch += skip as i64;
            target -= skip;
        }
        let first = sim.steps;
        let first_k = sim.epoch + first as i64 + 1;
        // the seeded drops of every step of the frame, and the plan of the
        // drawn drops' landings that stand in for some of them
        let seeded = if used[0] {
            self.seeded_drops(f, sim.epoch, first, target)
        } else {
            Vec::new()
        };
        let planned = seeded
            .len()
            .min(crate::resources::landings::MAX_PLANNED_STEPS);
        if used[0] && !seeded.is_empty() {
            // the frame's counts of impacts struck
            let n = self.ripples.cells() as u64;
            enc.clear_buffer(&self.ripples.impulse, n * n * 4, Some(COUNTER_BYTES));
            let counts: Vec<u32> = seeded.iter().map(|h| h.len() as u32).collect();
            self.landings
                .encode_plan(gpu, &mut enc, &self.plan, first_k, &counts);
        }
        let (mut drops, mut wheels_in_water) = (0usize, 0usize);
        let mut batch_uniforms = [Vec::new(), Vec::new()];
        let mut impacts: Vec<[f32; 4]> = Vec::new();
        let mut pending = 0usize;
        while sim.steps < target {
            let k = sim.epoch + sim.steps as i64 + 1;
            let parity = (sim.steps % 2) as usize;
            let j = (sim.steps - first) as usize;
            let empty = Vec::new();
            let hits = seeded.get(j).unwrap_or(&empty);
            let plan_of_step = (j < planned).then_some(j);
            let plan = match plan_of_step {
                Some(j) => [j as i32, first_k as i32, planned as i32],
                None => NOT_PLANNED,
            };
            let first_hit = impacts.len() as u32;
            drops += hits.len();
            impacts.extend_from_slice(hits);
            batch_uniforms[0].extend(self.ripples.step_bytes(
                self.settings.step_hz,
                [0.0, 0.0],
                (hits.len() as u32, first_hit),
                plan,
                &[],
            ));
            let wheels = if used[1] {
                self.wheels_at(f, k, origin, &sim.depth)
            } else {
                Vec::new()
            };
            wheels_in_water += wheels.len();
            batch_uniforms[1].extend(self.waves.step_bytes(
                self.settings.step_hz,
                origin,
                (0, 0),
                NOT_PLANNED,
                &wheels,
            ));
            // a grid at rest that nothing strikes this step stays at rest
            // (the step of zero states with no push gives zeros): the
            // start of a sample does not pay for the still water before
            // the first drop or wheel
            if used[0] && !(sim.at_rest[0] && hits.is_empty()) {
                sim.at_rest[0] = false;
                self.ripples.encode_step(
                    &mut enc,
                    &self.pipelines(),
                    parity,
                    pending,
                    hits.len() as u32,
                    plan_of_step,
                );
            }
            if used[1] && !(sim.at_rest[1] && wheels.is_empty()) {
                sim.at_rest[1] = false;
                self.waves
                    .encode_step(&mut enc, &self.pipelines(), parity, pending, 0, None);
            }
            sim.steps += 1;
            pending += 1;
            if pending == STEPS_PER_SUBMIT || sim.steps == target {
                gpu.queue
                    .write_buffer(&self.ripples.uniforms, 0, &batch_uniforms[0]);
                gpu.queue
                    .write_buffer(&self.waves.uniforms, 0, &batch_uniforms[1]);
                if !impacts.is_empty() {
                    gpu.queue.write_buffer(
                        &self.ripples.impacts,
                        0,
                        bytemuck::cast_slice(&impacts),
                    );
                }
                let batch = std::mem::replace(
                    &mut enc,
                    gpu.device.create_command_encoder(&Default::default()),
                );
                gpu.queue.submit([batch.finish()]);
                if sim.steps < target {
                    // the rings are rewritten for the next batch
                    gpu.wait("simulating the water")?;
                }
                pending = 0;
                impacts.clear();
                batch_uniforms = [Vec::new(), Vec::new()];
            }
        }
        // the frame's landings are taken (those of a frame the water
        // does not step are dropped)
        self.landings.encode_start(&mut enc);
        let parity = (sim.steps % 2) as usize;
        if used[0] {
            self.ripples
                .encode_pack(&mut enc, &self.pipelines(), parity);
        }
        if used[1] {
            self.waves.encode_pack(&mut enc, &self.pipelines(), parity);
        }
        gpu.queue.submit([enc.finish()]);
        let ran = sim.steps - first;
        let steps = sim.steps;
        if used[0] && ran > 0 {
            sim.unread = Some(ran);
        }
        for (i, (g, count)) in [(&self.ripples, drops), (&self.waves, wheels_in_water)]
            .into_iter()
            .enumerate()
        {
            let s = &mut sim.stats[i];
            if ran > 0 {
                s.impacts_per_s = (count as f64 * hz / ran as f64) as f32;
            }
            s.grid = [g.cells(), g.cells()];
            s.steps = steps;
        }
        Ok(())
    }

    /// The frame's water uniform: the grids' sides and origins, and which
    /// the material samples.
    fn write_frame(&self, gpu: &Gpu, used: [bool; 2], origin: [f32; 2]) {
        let flag = |b: bool| if b { 1.0 } else { 0.0 };
        let frame = [
            self.settings.ripples.size_m,
            flag(used[0]),
            0.0,
            0.0,
            origin[0],
            origin[1],
            self.settings.waves.size_m,
            flag(used[1]),
        ];
        gpu.queue
            .write_buffer(&self.frame, 0, bytemuck::cast_slice(&frame));
    }

    /// The waves' mask, where the material or its water changed.
    fn update_mask(&self, gpu: &Gpu, ctx: &FrameContext, sim: &mut SimState, origin: [f32; 2]) {
        let f = ctx.state;
        // the waves' mask, where the material or its water changed: the
        // material's water depth under the weather in steps of 1/200, so
        // the mask of a frame depends on its weather alone, not on the
        // frames before it
        // (a continuous frame, a clock playing fast: a coarser mask, of
        // coarser steps of the weather, as each costs a graph evaluation
        // per sample on the CPU)
        let (steps, samples) = if f.continuous {
            (10.0, MASK_SAMPLES / 4)
        } else {
            (200.0, MASK_SAMPLES)
        };
        let q = |x: f32| (x.max(0.0) * steps).round() as u32;
        let key = (
            ctx.material_generation,
            [
                q(f.weather.water_level),
                q(f.weather.wetness),
                q(f.weather.rain_rate),
                origin[0].to_bits(),
                origin[1].to_bits(),
                samples as u32,
            ],
        );
        if sim.mask_key != Some(key) {
            let [level, wetness, rain] = [key.1[0], key.1[1], key.1[2]].map(|v| v as f32 / steps);
            let weather = crate::frame::FrameState {
                weather: rainforge_graph::WeatherBlock {
                    water_level: level,
                    wetness,
                    rain_rate: rain,
                    ..f.weather
                },
                ..*f
            };
            sim.depth = self.depth_grid(ctx.water, &weather, origin, samples);
            let mask: Vec<f32> = sim
                .depth
                .iter()
                .map(|d| (d * 25.0).clamp(0.0, 1.0))
                .collect();
            gpu.queue
                .write_buffer(&self.waves.mask, 0, bytemuck::cast_slice(&mask));
            sim.mask_key = Some(key);
        }
    }

    /// The seeded drops of steps `first..target` after `epoch`.
    fn seeded_drops(
        &self,
        f: &crate::frame::FrameState,
        epoch: i64,
        first: u64,
        target: u64,
    ) -> Vec<Vec<[f32; 4]>> {
        (first..target.max(first))
            .map(|s| {
                ripple_impacts(
                    &self.settings.ripples,
                    self.settings.step_hz,
                    self.seed.load(std::sync::atomic::Ordering::Relaxed),
                    epoch + s as i64 + 1,
                    f.drop_flux_m2_s,
                    f.weather.rain_rate,
                )
            })
            .collect()
    }
}
