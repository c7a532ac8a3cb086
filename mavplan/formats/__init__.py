"""Mission files: QGroundControl .plan, Mission Planner .waypoints, GeoJSON and KML.

Writers turn a :class:`~mavplan.mission.model.Mission` into text (nothing touches the disk until
every requested file has been rendered, so an error never leaves some files written and
others not); readers (.plan and .waypoints) turn files from mavplan or other tools back into
a Mission, with one-line errors naming the file and the line or JSON path.
"""
