# Windows line endings are accepted.
# exit: 0
printf 'let x = 1 m\r\nsubject P01 {\r\n  mass = 79.9 kg\r\n  height = 1.82 m\r\n}\r\n'
