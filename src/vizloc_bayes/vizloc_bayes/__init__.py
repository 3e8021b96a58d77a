"""vizloc_bayes: grid Bayes localization over the probability cube (paper section 2.1).

- :mod:`~vizloc_bayes.params`: :class:`~vizloc_bayes.params.BayesParams` and the presets;
- :mod:`~vizloc_bayes.grid`: :class:`~vizloc_bayes.grid.BayesGrid`, the cube (the Localizer
  protocol) composed of
- :mod:`~vizloc_bayes.motion` (the shift with sub-cell residuals, the blur),
  :mod:`~vizloc_bayes.drive` (the heading motion model), :mod:`~vizloc_bayes.observe` (the per-beacon
  observation as one compiled pass) and
- :mod:`~vizloc_bayes.estimation` (the mode, the window estimate, the top cells);
- :mod:`~vizloc_bayes.node` (``bayes_node``, ROS 2) and :mod:`~vizloc_bayes.localize_bag`
  (``localize_bag``, offline, no rclpy).

The submodules are imported by name; importing the package imports none of them.
"""

__all__: list[str] = []
