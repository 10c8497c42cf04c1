"""The command line's tree, for the tests that walk every command (the top group loads its commands lazily)."""


def subcommands(group):
    """{name: click command} of a group's commands, each loaded."""
    return {name: group.get_command(None, name) for name in group.list_commands(None)}


def leaf_commands(group, path=()):
    """(path of names, click command) of every command below `group`, subgroups walked."""
    for name, command in subcommands(group).items():
        if hasattr(command, "commands"):
            yield from leaf_commands(command, path + (name,))
        else:
            yield path + (name,), command
