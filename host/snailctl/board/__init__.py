"""Talking to a board: ports.py opens URLs and explains failures, client.py is the BoardClient (stop-and-wait,
retransmission, board operations), session.py runs / saves / forgets and summarises.
"""
