"""Talking to a board: ports.py opens URLs and explains failures, client.py is the BoardClient (stop-and-wait,
retransmission, board operations), session.py runs / saves / forgets on a connected BoardClient and returns
what the board did (connected() is the one place that opens a port).
"""
