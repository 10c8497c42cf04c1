"""snailctl: plan, predict, upload and run gaits on the friction-driven three-foot snail robot.

The public API a script or notebook imports (loaded on first use, so `import snailctl` is cheap):

    Gait, predict, sweep          the schedules (snailctl.gait), the quasi-static model (snailctl.model)
    load_robot, predict_dynamic   robot files and the dynamic model (mass, stick-slip, servo limits)
    KnotGait, load_gait, design_gait   gaits from knots, gait files, the optimiser (docs/gaits.md)
    load_calibration, DEFAULT_CALIBRATION
    build_table, make_plan        gait + calibration -> the firmware's table, checked
    connected                     a connected BoardClient on a port (a real UNO, snailsim://, avrsim://), closed after
    run, save, forget, status, stop, release, identify   what the CLI's board commands do, on a connected board
    run_motion                    what a run did (run's RunRecord) as motion: predicted, simulated, measured
    open_port, BoardClient        the port and the client beneath connected()
    SnailError, UsageError, BoardError           the exception tree (snailctl.errors)

A script opens a port once and does as much as it likes on it (an UNO resets each time its port opens):

    plan = snailctl.make_plan(snailctl.Gait("cosine-line", phase_s=5.0), snailctl.DEFAULT_CALIBRATION, 2)
    with snailctl.connected("snailsim://", plan.calibration) as board:
        record = snailctl.run(board, plan)
    motion = snailctl.run_motion(plan, record)

`__version__` is the host's version, `PROTOCOL_VERSION` the wire protocol it speaks.
"""
import importlib

__version__ = "0.1.0"

_API = {
    "Gait": ("snailctl.gait.schedule", "Gait"),
    "predict": ("snailctl.model.quasistatic", "predict"),
    "sweep": ("snailctl.model.quasistatic", "sweep"),
    "load_robot": ("snailctl.model.robot", "load"),
    "predict_dynamic": ("snailctl.model.dynamic", "predict"),
    "KnotGait": ("snailctl.gait.knots", "KnotGait"),
    "load_gait": ("snailctl.gait.gaitfile", "load"),
    "design_gait": ("snailctl.design.search", "design"),
    "load_calibration": ("snailctl.table.calibration", "load"),
    "DEFAULT_CALIBRATION": ("snailctl.table.calibration", "DEFAULT"),
    "build_table": ("snailctl.table.build", "build_table"),
    "make_plan": ("snailctl.table.build", "make_plan"),
    "open_port": ("snailctl.board.ports", "open_port"),
    "BoardClient": ("snailctl.board.client", "BoardClient"),
    "connected": ("snailctl.board.session", "connected"),
    "run": ("snailctl.board.session", "run"),
    "save": ("snailctl.board.session", "save"),
    "forget": ("snailctl.board.session", "forget"),
    "status": ("snailctl.board.session", "status"),
    "stop": ("snailctl.board.session", "stop"),
    "release": ("snailctl.board.session", "release"),
    "identify": ("snailctl.board.session", "identify"),
    "run_motion": ("snailctl.model.measure", "run_motion"),
    "SnailError": ("snailctl.errors", "SnailError"),
    "UsageError": ("snailctl.errors", "UsageError"),
    "BoardError": ("snailctl.errors", "BoardError"),
    "PROTOCOL_VERSION": ("snailctl.wire.defs", "VERSION"),
}
__all__ = ["__version__", *_API]


def __getattr__(name):
    try:
        module, attr = _API[name]
    except KeyError:
        raise AttributeError(f"module 'snailctl' has no attribute {name!r}") from None
    value = getattr(importlib.import_module(module), attr)
    globals()[name] = value
    return value


def __dir__():
    return sorted(__all__)
