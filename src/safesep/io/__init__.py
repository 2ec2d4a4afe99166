"""What goes in and out: the file formats (:mod:`safesep.io.formats`), the text the commands
print (:mod:`safesep.io.text`), and at this level the command glue: the loaded mission of every
command, the release plan's files, JSON, document control and output folders.

Layer of docs/architecture.md: its modules import only this package and the ones below it; inside
it, ``formats`` and ``text`` import neither each other's modules nor the glue at this level.
"""
