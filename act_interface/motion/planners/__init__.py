"""One planner per motion type (``ptp``, ``cartesian`` with its ``jointpath``, ``gripper``,
``sampled_motion``), the facade that builds them for one robot (``planner.MotionPlanner``), and
opt-in blending (``blend``).  ``act_interface.motion`` re-exports the public names; this folder
only groups the modules."""
