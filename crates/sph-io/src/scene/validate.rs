//! The physics checks of [`Scene::validate`]: every problem is collected, none stops the pass.

use super::{
    BoundarySpec, ExactSpec, FormulationName, Issue, LatticeKind, RENDER_FIELDS, Scene, SetupSpec,
    ShapeSpec, SourceSpec,
};
use sph_eos::EosRegistry;
use std::collections::BTreeSet;

struct Checker {
    issues: Vec<Issue>,
}

impl Checker {
    fn push(&mut self, key: impl Into<String>, message: impl Into<String>) {
        self.issues.push(Issue {
            key: key.into(),
            message: message.into(),
        });
    }

    /// `value` must satisfy `ok`; otherwise report it with the allowed range.
    fn range(&mut self, key: &str, value: f64, allowed: &str, ok: impl Fn(f64) -> bool) {
        if !(value.is_finite() || allowed.ends_with("inf]")) || !ok(value) {
            self.push(
                key,
                format!("= {value} is outside the allowed range {allowed}"),
            );
        }
    }

    fn positive(&mut self, key: &str, value: f64) {
        self.range(key, value, "(0, inf)", |v| v > 0.0);
    }

    fn non_negative(&mut self, key: &str, value: f64) {
        self.range(key, value, "[0, inf)", |v| v >= 0.0);
    }

    /// A vector of length `dim` with finite entries.
    fn vector(&mut self, key: &str, v: &[f64], dim: usize) -> bool {
        if v.len() != dim {
            self.push(
                key,
                format!(
                    "has {} components; `scene.dim` = {dim} needs {dim}",
                    v.len()
                ),
            );
            return false;
        }
        if let Some(x) = v.iter().find(|x| !x.is_finite()) {
            self.push(key, format!("contains {x}; components must be finite"));
            return false;
        }
        true
    }

    fn window(&mut self, key: &str, w: &Option<[f64; 2]>) {
        if let Some([a, b]) = w
            && !(a.is_finite() && b.is_finite() && a < b)
        {
            self.push(key, format!("= [{a}, {b}] must be finite with a < b"));
        }
    }
}

pub(super) fn validate(s: &Scene) -> Vec<Issue> {
    let mut c = Checker { issues: Vec::new() };
    let dim = s.scene.dim;
    if s.scene.name.trim().is_empty() || s.scene.name.contains(['/', '\\']) {
        c.push(
            "scene.name",
            "must be non-empty without path separators (it names the output directory)",
        );
    }
    if !(1..=3).contains(&dim) {
        c.push(
            "scene.dim",
            format!("= {dim} is outside the allowed values 1, 2, 3"),
        );
        // Every vector check below would fail too; report the root cause only.
        return c.issues;
    }
    c.positive("scene.end_time", s.scene.end_time);

    // Domain.
    let d = &s.domain;
    let lo_ok = d.lo.as_ref().map(|v| c.vector("domain.lo", v, dim));
    let hi_ok = d.hi.as_ref().map(|v| c.vector("domain.hi", v, dim));
    match (&d.lo, &d.hi) {
        (Some(lo), Some(hi)) if lo_ok == Some(true) && hi_ok == Some(true) => {
            for a in 0..dim {
                if lo[a] >= hi[a] || lo[a].is_nan() || hi[a].is_nan() {
                    c.push(
                        format!("domain.hi.{a}"),
                        format!("= {} must exceed domain.lo.{a} = {}", hi[a], lo[a]),
                    );
                }
            }
        }
        (Some(_), None) => c.push("domain.hi", "is missing; give both `lo` and `hi`"),
        (None, Some(_)) => c.push("domain.lo", "is missing; give both `lo` and `hi`"),
        _ => {}
    }
    if let Some(p) = &d.periodic {
        if p.len() != dim {
            c.push(
                "domain.periodic",
                format!("has {} entries; `scene.dim` = {dim} needs {dim}", p.len()),
            );
        } else if p.iter().any(|&b| b) && (d.lo.is_none() || d.hi.is_none()) {
            c.push("domain.periodic", "needs `domain.lo` and `domain.hi`");
        }
    }

    // Kernel, viscosity, SPH, integrator.
    c.range("kernel.n_per_h", s.kernel.n_per_h, "(0, 64]", |v| {
        v > 0.0 && v <= sph_kernels::N_PER_H_MAX
    });
    c.positive("kernel.h_min", s.kernel.h_min);
    c.range("kernel.h_max", s.kernel.h_max, "(h_min, inf)", |v| {
        v > s.kernel.h_min
    });
    c.non_negative("viscosity.c_l", s.viscosity.c_l);
    c.non_negative("viscosity.c_q", s.viscosity.c_q);
    c.positive("viscosity.epsilon2", s.viscosity.epsilon2);
    c.range("sph.xsph", s.sph.xsph, "[0, 1]", |v| {
        (0.0..=1.0).contains(&v)
    });
    let i = &s.integrator;
    c.range("integrator.cfl", i.cfl, "(0, 1]", |v| v > 0.0 && v <= 1.0);
    c.range("integrator.dt_growth", i.dt_growth, "[1, inf)", |v| {
        v >= 1.0
    });
    c.non_negative("integrator.dt_min", i.dt_min);
    if let Some(m) = i.dt_max {
        c.range("integrator.dt_max", m, "(dt_min, inf)", |v| v > i.dt_min);
    }
    if let Some(m) = i.dt_initial {
        c.positive("integrator.dt_initial", m);
    }
    c.non_negative("integrator.skin_fraction", i.skin_fraction);
    c.non_negative(
        "integrator.negative_energy_tolerance",
        i.negative_energy_tolerance,
    );
    c.range(
        "integrator.step_retries",
        f64::from(i.step_retries),
        "[0, 50]",
        |v| v <= 50.0,
    );
    c.range(
        "integrator.dt_check_fraction",
        i.dt_check_fraction,
        "[0, 1]",
        |v| (0.0..=1.0).contains(&v),
    );

    // Materials.
    if s.materials.is_empty() {
        c.push(
            "materials",
            "is empty; a scene needs at least one [[materials]] entry",
        );
    }
    let registry = EosRegistry::with_builtins();
    let mut names = BTreeSet::new();
    for (k, m) in s.materials.iter().enumerate() {
        if m.name.trim().is_empty() {
            c.push(format!("materials.{k}.name"), "must not be empty");
        }
        if !names.insert(m.name.as_str()) {
            c.push(
                format!("materials.{k}.name"),
                format!("`{}` is used twice; names must be unique", m.name),
            );
        }
        // Third-party EOS types may be registered later by an application: only the
        // built-in ones can be checked here.
        if registry.contains(&m.eos.kind)
            && let Err(e) = registry.build_spec(&m.eos)
        {
            c.push(format!("materials.{k}.eos"), e.to_string());
        }
        if let Some(spec) = &m.strength {
            match spec.build() {
                Err(e) => c.push(format!("materials.{k}.strength"), e.to_string()),
                // Classic SPH and PSPH carry no deviatoric stress here: running a solid
                // with them would silently treat it as a fluid.
                Ok(model) if model.is_solid() && s.scene.formulation != FormulationName::Fsisph => {
                    c.push(
                        format!("materials.{k}.strength"),
                        format!(
                            "a solid needs scene.formulation = \"fsisph\" (this scene runs \"{}\", which has no deviatoric stress)",
                            s.scene.formulation.as_str()
                        ),
                    )
                }
                Ok(_) => {}
            }
        }
    }

    if let Some(setup) = &s.setup {
        validate_setup(&mut c, s, setup, &names);
    }
    validate_references(&mut c, s);

    // Regions.
    if s.regions.is_empty() && s.setup.is_none() {
        c.push(
            "regions",
            "is empty; a scene needs at least one [[regions]] entry",
        );
    }
    for (k, r) in s.regions.iter().enumerate() {
        let key = |f: &str| format!("regions.{k}.{f}");
        if !names.contains(r.material.as_str()) {
            let known: Vec<_> = s.materials.iter().map(|m| m.name.as_str()).collect();
            c.push(
                key("material"),
                format!(
                    "`{}` is not a material of this scene (known: {})",
                    r.material,
                    known.join(", ")
                ),
            );
        }
        match &r.shape {
            ShapeSpec::Box { lo, hi } => {
                let ok = c.vector(&key("shape.lo"), lo, dim) & c.vector(&key("shape.hi"), hi, dim);
                if ok {
                    for a in 0..dim {
                        if lo[a] >= hi[a] || lo[a].is_nan() || hi[a].is_nan() {
                            c.push(key(&format!("shape.hi.{a}")), format!("= {} must exceed shape.lo.{a} = {} (the region would be empty)", hi[a], lo[a]));
                        }
                    }
                }
            }
            ShapeSpec::Ball { center, radius } => {
                c.vector(&key("shape.center"), center, dim);
                c.positive(&key("shape.radius"), *radius);
            }
        }
        let given = usize::from(r.spacing.is_some())
            + usize::from(r.n.is_some())
            + usize::from(r.mass_match);
        if given != 1 {
            c.push(
                key("spacing"),
                format!("give exactly one of `spacing`, `n`, `mass_match = true` (found {given})"),
            );
        }
        if let Some(dx) = r.spacing {
            c.positive(&key("spacing"), dx);
        }
        if let Some(n) = &r.n {
            if n.len() != dim {
                c.push(
                    key("n"),
                    format!("has {} entries; `scene.dim` = {dim} needs {dim}", n.len()),
                );
            } else if n.contains(&0) {
                c.push(key("n"), "entries must be at least 1");
            }
            if r.lattice == LatticeKind::Hexagonal {
                c.push(
                    key("n"),
                    "a hexagonal lattice takes `spacing` (or `mass_match`), not `n`",
                );
            }
        }
        if r.mass_match && k == 0 {
            c.push(
                key("mass_match"),
                "region 0 is the mass reference; give it `spacing` or `n`",
            );
        }
        if r.lattice == LatticeKind::Hexagonal && dim != 2 {
            c.push(
                key("lattice"),
                format!("`hexagonal` needs `scene.dim` = 2 (found {dim})"),
            );
        }
        c.positive(&key("rho"), r.rho);
        match (r.pressure, r.u) {
            (Some(p), None) => c.non_negative(&key("pressure"), p),
            (None, Some(u)) => c.non_negative(&key("u"), u),
            _ => c.push(key("pressure"), "give exactly one of `pressure` and `u`"),
        }
        if let Some(v) = &r.velocity {
            c.vector(&key("velocity"), v, dim);
        }
    }

    for (k, b) in s.boundaries.iter().enumerate() {
        let (axis, position) = b.plane();
        let (axis, position) = (&axis, &position);
        if let BoundarySpec::Inflow {
            material,
            rho,
            pressure,
            u,
            speed,
            spacing,
            ..
        } = b
        {
            let key = |f: &str| format!("boundaries.{k}.{f}");
            if !s.materials.iter().any(|m| &m.name == material) {
                c.push(
                    key("material"),
                    format!("`{material}` is not a `materials.name`"),
                );
            }
            c.positive(&key("rho"), *rho);
            c.positive(&key("speed"), *speed);
            c.positive(&key("spacing"), *spacing);
            match (pressure, u) {
                (Some(p), None) => c.non_negative(&key("pressure"), *p),
                (None, Some(u)) => c.non_negative(&key("u"), *u),
                _ => c.push(key("pressure"), "give exactly one of `pressure` and `u`"),
            }
            // The layer spans the domain across the flow: those axes need bounds.
            for a in (0..dim).filter(|a| a != axis) {
                let bounded = s.domain.lo.as_ref().is_some_and(|l| l.len() > a)
                    && s.domain.hi.as_ref().is_some_and(|h| h.len() > a);
                if !bounded {
                    c.push(
                        key("axis"),
                        format!(
                            "an inflow across a {dim}-D domain needs `domain.lo`/`domain.hi` on axis {a} (the layer spans it)"
                        ),
                    );
                }
            }
        }
        if *axis >= dim {
            c.push(
                format!("boundaries.{k}.axis"),
                format!("= {axis} is outside the allowed range [0, {}]", dim - 1),
            );
        }
        c.range(
            &format!("boundaries.{k}.position"),
            *position,
            "(-inf, inf)",
            f64::is_finite,
        );
        if *axis < dim
            && s.domain
                .periodic
                .as_ref()
                .is_some_and(|p| p.get(*axis) == Some(&true))
        {
            c.push(
                format!("boundaries.{k}.axis"),
                format!(
                    "axis {axis} is periodic; a wall or an open plane and periodicity exclude each other"
                ),
            );
        }
    }
    if let Some(g) = &s.gravity {
        c.vector("gravity.g", &g.g, dim);
    }
    for (k, src) in s.sources.iter().enumerate() {
        let SourceSpec::EnergyPoint {
            energy,
            center,
            particles,
            ..
        } = src;
        c.positive(&format!("sources.{k}.energy"), *energy);
        c.vector(&format!("sources.{k}.center"), center, dim);
        if *particles == 0 {
            c.push(
                format!("sources.{k}.particles"),
                "= 0 is outside the allowed range [1, inf)",
            );
        }
    }

    let o = &s.output;
    if let Some(dt) = o.snapshot_every {
        c.positive("output.snapshot_every", dt);
    }
    if !RENDER_FIELDS.contains(&o.render_field.as_str()) {
        c.push(
            "output.render_field",
            format!(
                "`{}` is not one of {}",
                o.render_field,
                RENDER_FIELDS.join(", ")
            ),
        );
    }
    if o.checkpoint_every == Some(0) {
        c.push(
            "output.checkpoint_every",
            "= 0 is outside the allowed range [1, inf) (steps)",
        );
    }
    if let Some(w) = o.checkpoint_wall_seconds {
        c.positive("output.checkpoint_wall_seconds", w);
    }

    match &s.exact {
        Some(ExactSpec::Riemann {
            gamma,
            x0,
            left,
            right,
            window,
            ..
        }) => {
            if dim != 1 {
                c.push(
                    "exact.type",
                    format!("`riemann` needs `scene.dim` = 1 (found {dim})"),
                );
            }
            c.range("exact.gamma", *gamma, "(1, inf)", |g| g > 1.0);
            c.range("exact.x0", *x0, "(-inf, inf)", f64::is_finite);
            for (side, st) in [("left", left), ("right", right)] {
                c.positive(&format!("exact.{side}.rho"), st.rho);
                let p_inf = st.p_inf.unwrap_or(0.0);
                c.non_negative(&format!("exact.{side}.p_inf"), p_inf);
                c.range(&format!("exact.{side}.p"), st.p, "(-p_inf, inf)", |p| {
                    p > -p_inf || (p == 0.0 && p_inf == 0.0)
                });
                if let Some(g) = st.gamma {
                    c.range(&format!("exact.{side}.gamma"), g, "(1, inf)", |g| g > 1.0);
                }
                c.range(
                    &format!("exact.{side}.v"),
                    st.v,
                    "(-inf, inf)",
                    f64::is_finite,
                );
            }
            c.window("exact.window", window);
        }
        Some(ExactSpec::Noh {
            gamma,
            rho0,
            v0,
            center,
            window,
            ..
        }) => {
            c.range("exact.gamma", *gamma, "(1, inf)", |g| g > 1.0);
            c.positive("exact.rho0", *rho0);
            c.positive("exact.v0", *v0);
            if let Some(cn) = center {
                c.vector("exact.center", cn, dim);
            }
            c.window("exact.window", window);
        }
        Some(ExactSpec::Sedov {
            energy,
            rho0,
            gamma,
            center,
            window,
        }) => {
            c.positive("exact.energy", *energy);
            c.positive("exact.rho0", *rho0);
            c.range("exact.gamma", *gamma, "(1, 2)", |g| g > 1.0 && g < 2.0);
            c.vector("exact.center", center, dim);
            c.window("exact.window", window);
        }
        None => {}
    }
    c.issues
}

/// `[setup]`: a 2-D problem that owns the particles, domain, boundaries and gravity.
fn validate_setup(c: &mut Checker, s: &Scene, setup: &SetupSpec, names: &BTreeSet<&str>) {
    let kind = setup.name();
    if s.scene.dim != 2 {
        c.push(
            "scene.dim",
            format!("= {}; setup `{kind}` is 2-D (needs 2)", s.scene.dim),
        );
    }
    let owned = [
        ("regions", !s.regions.is_empty()),
        ("domain", s.domain.lo.is_some() || s.domain.hi.is_some()),
        ("boundaries", !s.boundaries.is_empty()),
        ("gravity", s.gravity.is_some()),
    ];
    for (key, present) in owned {
        if present {
            c.push(
                key,
                format!("is set by setup `{kind}`; remove it from the scene"),
            );
        }
    }
    let mats = setup.materials();
    if mats.len() != 2 {
        c.push(
            "setup.materials",
            format!("has {} names; setup `{kind}` needs 2", mats.len()),
        );
    }
    for (k, m) in mats.iter().enumerate() {
        if !names.contains(m.as_str()) {
            c.push(
                format!("setup.materials.{k}"),
                format!("`{m}` is not a material of this scene"),
            );
        }
    }
    let count = |c: &mut Checker, key: &str, n: usize, min: usize| {
        if n < min {
            c.push(
                key,
                format!("= {n} is outside the allowed range [{min}, inf)"),
            );
        }
    };
    match setup {
        SetupSpec::KhMcnally(k) | SetupSpec::KhSharp(k) => {
            count(c, "setup.n", k.n, 4);
            c.non_negative("setup.amplitude", k.amplitude);
            c.positive("setup.rho_outer", k.rho_outer);
            c.positive("setup.rho_inner", k.rho_inner);
            c.non_negative("setup.speed", k.speed);
            c.positive("setup.pressure", k.pressure);
        }
        SetupSpec::RayleighTaylor(r) => {
            count(c, "setup.nx", r.nx, 4);
            count(c, "setup.ny", r.ny, 4);
            c.range("setup.amplitude", r.amplitude, "[0, 0.5)", |a| {
                (0.0..0.5).contains(&a)
            });
            c.positive("setup.rho_heavy", r.rho_heavy);
            c.positive("setup.rho_light", r.rho_light);
            c.positive("setup.pressure", r.pressure);
            c.positive("setup.g", r.g);
        }
        SetupSpec::Blob(b) => {
            count(c, "setup.nx", b.nx, 4);
            count(c, "setup.ny", b.ny, 4);
            c.non_negative("setup.mach", b.mach);
            c.positive("setup.chi", b.chi);
        }
        SetupSpec::ShockWaterColumn(w) => {
            count(c, "setup.n_radius", w.n_radius, 2);
            c.positive("setup.radius", w.radius);
            c.positive("setup.rho_air", w.rho_air);
            c.positive("setup.pressure", w.pressure);
            c.positive("setup.rho_water", w.rho_water);
            c.range("setup.mach", w.mach, "[1, inf)", |m| m >= 1.0);
        }
    }
    if let Some(e) = s.output.diagnostics_every {
        c.positive("output.diagnostics_every", e);
    }
}

/// `[output] references`: finite values.
fn validate_references(c: &mut Checker, s: &Scene) {
    for (name, v) in &s.output.references {
        c.range(
            &format!("output.references.{name}"),
            *v,
            "(-inf, inf)",
            f64::is_finite,
        );
    }
}
