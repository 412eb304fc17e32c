"""The code-generation wing: one shape file in, one self-checked numpy module out.

Stages, in data-flow order (each a module of this package):

1. ``shape_file`` reads ``shapes/NAME.py`` (an AST whitelist, ``safe_expr``; nothing executed);
2. ``validate`` checks the rules (only ξ, real, continuous, r(0) = 0 …; r(1) is END_LEVEL) and
   ``pieces`` splits Piecewise/Abs/Min/Max shapes at their breakpoints;
3. ``derive`` integrates Eq. (13) in closed form, Φ = Σ e^{cγ} N_c(γ)/Q(γ); ``moments``
   gives the raised-precision moments of r̃; ``series`` the disks about the removable
   points (the roots of Q); ``outer`` the closed form in u = 1/γ outside them;
   ``fallback`` (algebraic ends) and ``end_expansion`` (analytic ends) where there is no
   elementary closed form; ``partial`` the partial DAF Φ(γ, s) of every shape (Taylor
   panels × φ_k functions, for the forces during the passage);
4. ``printer`` (a strict NumPyPrinter) and ``render`` (Jinja, StrictUndefined, the templates
   in ``templates/``) write the module; ``build`` runs the stages for one shape, and
   ``selfcheck`` measures the written code against raised-precision references before
   anything is kept;
5. ``generate`` builds a whole folder with a cache, switches it in atomically (a manifest
   in ``__init__``), and ``--check``; ``limits`` holds the parse bounds and the per-stage
   time limits.

The runtime (``dafgen.vehicle.vehicle`` and friends) never imports this package: the generated
modules need numpy only. ``symbols`` holds ξ and γ (sympy).
"""
