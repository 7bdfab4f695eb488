"""Running a scene: schema, schedules, guards, outputs, checkpoints and the one run loop."""
