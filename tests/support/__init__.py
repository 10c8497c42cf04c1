"""What the tests and the bench scripts share: golden-vector readers, snailsim helpers, the conformance
suite's boards and tables, a fault injector, the checkout's paths. Never shipped with snailctl.
"""
