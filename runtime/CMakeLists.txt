# runtime: populated by its issue; see README.md.
