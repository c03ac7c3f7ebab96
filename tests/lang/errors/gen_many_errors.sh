# 10,000 broken lines: the first 20 errors are reported, then one note, then the loader stops.
# expect: 31:5: error: expected a name after 'let', found '='
# expect: 32:5: error: expected a name after 'let', found '='
# expect: 33:5: error: expected a name after 'let', found '='
# expect: 34:5: error: expected a name after 'let', found '='
# expect: 35:5: error: expected a name after 'let', found '='
# expect: 36:5: error: expected a name after 'let', found '='
# expect: 37:5: error: expected a name after 'let', found '='
# expect: 38:5: error: expected a name after 'let', found '='
# expect: 39:5: error: expected a name after 'let', found '='
# expect: 40:5: error: expected a name after 'let', found '='
# expect: 41:5: error: expected a name after 'let', found '='
# expect: 42:5: error: expected a name after 'let', found '='
# expect: 43:5: error: expected a name after 'let', found '='
# expect: 44:5: error: expected a name after 'let', found '='
# expect: 45:5: error: expected a name after 'let', found '='
# expect: 46:5: error: expected a name after 'let', found '='
# expect: 47:5: error: expected a name after 'let', found '='
# expect: 48:5: error: expected a name after 'let', found '='
# expect: 49:5: error: expected a name after 'let', found '='
# expect: 50:5: error: expected a name after 'let', found '='
# expect-stderr: error: too many errors (limit 20); stopping
# exit: 1
# The study starts with 30 comment lines, so the broken lines are lines 31 onwards.
i=0
while [ $i -lt 30 ]; do echo "# comment $i"; i=$((i + 1)); done
i=0
while [ $i -lt 10000 ]; do echo "let = $i"; i=$((i + 1)); done
