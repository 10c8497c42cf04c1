"""Experiments: protocols of many trials (the paper's section IV), their runner, the lab notebook, tracking imports."""
