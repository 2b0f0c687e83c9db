"""The command line, `python -m host_sim COMMAND` and `host-sim COMMAND`: one module per
subcommand, put together by main; common holds the argument types they share.
"""
