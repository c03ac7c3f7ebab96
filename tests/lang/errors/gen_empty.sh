# An empty file: a valid study with nothing in it (an empty plan).
# exit: 0
:
