"""The smoother every planner's raw path passes through, one module per stage, in the order
smooth() runs them: shortcut, tauten, merge (short legs), arcs (turn radius), legs (split);
never closer than the wingspan (see mavplan.planning.smoothing.smooth)."""
