"""Plots and reports of models and simulation runs; they read the core and ``sim``'s results.

Nothing in the core or in :mod:`steadyarm.sim` imports this package. The model modules need
only the core (the model command runs without MuJoCo); the others need the ``sim`` extra.

- :mod:`~steadyarm.report.model_json`: a torque-limit model as JSON (``steadyarm.model/1``).
- :mod:`~steadyarm.report.model_plot`: its plot (support polygon, torque-set slices).
- :mod:`~steadyarm.report.model_report`: the model of every built-in robot at its poses, and
  one model's force limits as text.
- :mod:`~steadyarm.report.sim_plots`: the plots of a scenario's runs.
- :mod:`~steadyarm.report.sim_summary`: the report's opening sentences and summary figure.
- :mod:`~steadyarm.report.sim_table`: the table of every run, its glossary, failures in words.
- :mod:`~steadyarm.report.clips`: a scenario's runs side by side as an animated WebP.
- :mod:`~steadyarm.report.fault_report`: the fault-injection table, reasons and plots.
- :mod:`~steadyarm.report.sim_report`: the HTML report of simulation runs, ``sim.json``, and a
  run's one-line summary.
- :mod:`~steadyarm.report.render`: images from MuJoCo's offscreen renderer.
- :mod:`~steadyarm.report.figures`, :mod:`~steadyarm.report.html_page`: what those share.
"""
