"""The commands the CLI runs: each computes with the core or the simulation, then reports.

- :mod:`~steadyarm.commands.model`: ``steadyarm model``, the torque-limit model at a pose.
- :mod:`~steadyarm.commands.simulation`: ``steadyarm sim``, ``demo`` and ``faults``, the MuJoCo
  runs and their reports (needs the ``sim`` extra, so it is imported only by those commands).

Each returns an exit code (:mod:`~steadyarm.commands.exit_codes`) and prints what it did; a
steadyarm error is a message on stderr, never a traceback. Layers: the commands sit on
:mod:`steadyarm.sim` and :mod:`steadyarm.report`; neither imports them.
"""
