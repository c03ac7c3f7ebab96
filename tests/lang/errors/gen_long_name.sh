# A 1 MB name, used misspelt: the message must stay readable (the name is shortened).
# expect: 2:9: error: unknown name 'bbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbb...'
# exit: 1
head -c 1048576 /dev/zero | tr '\0' 'a' | sed 's/^/let /; s/$/ = 1/'
printf '\nlet y = '
head -c 1048576 /dev/zero | tr '\0' 'b'
printf '\n'
