"""Searches over kick parameters: keyframe angles, reach gains, aim tables, distance curves.

Each search plays its candidates as kick files through ``kicklab.evaluation.play_trials``
(the evaluation engine's episodes), reports progress through a callback of
``kicklab.tuning.search`` events and returns what it found; the ``kicklab tune`` commands
draw and write.
"""
