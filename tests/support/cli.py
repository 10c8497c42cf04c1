"""The command line's tree, for the tests that walk every command."""


def leaf_commands(group, path=()):
    """(path of names, click command) of every command below `group`, subgroups walked."""
    for name, command in group.commands.items():
        if hasattr(command, "commands"):
            yield from leaf_commands(command, path + (name,))
        else:
            yield path + (name,), command
