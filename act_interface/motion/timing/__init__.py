"""The time laws of the motion core: the one Ruckig wrapper (``trajectory``), the time law of
the path parameter (``timelaw``), the joint-limited path law (``pathlaw`` on the ``topp`` speed
profile, made jerk-limited by ``smoothed``).  ``act_interface.motion`` re-exports the public
names; this folder only groups the modules."""
