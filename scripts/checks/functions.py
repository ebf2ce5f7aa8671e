"""scripts/checks/functions.py — the function definitions in a C++ file and their lengths, found
by matching braces on code with comments, literals and preprocessor lines blanked."""
import re

from checks.source_tree import line_of, split_cxx

_CONTAINER = re.compile(r"\b(namespace|class|struct|union|enum)\b")
# What may follow a function's parameter list before its body.
_AFTER_PARAMS = re.compile(
    r"^\s*(?:(?:const|volatile|noexcept|override|final|mutable|try|&&|&)\b\s*|&&?\s*|->[^{;=]*)*$")
# A possibly qualified name (ns::Class<T>::f, ~Class, operator_) just before the parameters.
_NAME = re.compile(r"((?:~?[A-Za-z_]\w*\s*(?:<[^<>()]*>)?\s*::\s*)*"
                   r"(?:operator\s*[^\s(]+|~?[A-Za-z_]\w*))\s*$")
_CTOR_INIT = re.compile(r"\)\s*(?:noexcept\s*)?:(?!:)")
_LAMBDA = re.compile(r"([A-Za-z_]\w*)\s*(?:\{[^{}]*\})?\s*=\s*\[[^\]]*\]\s*(?:\([^)]*\))?[^=]*$")


class Function:
    def __init__(self, name, first_line, last_line):
        self.name = name
        self.first_line = first_line  # the line of the body's opening brace
        self.last_line = last_line  # the line of its closing brace

    @property
    def lines(self):
        """The body's length: from the line of `{` to the line of `}`, both counted."""
        return self.last_line - self.first_line + 1


def _top_level(head):
    """`head` with everything inside (...) blanked, so only the outermost tokens remain."""
    out, depth = [], 0
    for ch in head:
        if ch == "(":
            depth += 1
            out.append("(" if depth == 1 else " ")
        elif ch == ")":
            out.append(")" if depth == 1 else " ")
            depth = max(0, depth - 1)
        else:
            out.append(ch if depth == 0 else " ")
    return "".join(out)


def _strip_template(head):
    """`head` without its `template <...>` parameter lists (their defaults hold `=`)."""
    while True:
        m = re.search(r"\btemplate\s*<", head)
        if not m:
            return head
        depth, j = 0, m.end() - 1
        while j < len(head):
            depth += {"<": 1, ">": -1}.get(head[j], 0)
            if depth == 0:
                break
            j += 1
        head = head[: m.start()] + head[j + 1:]


def _strip_operator(head):
    # operator=, operator(), operator< ... would read as an assignment or a call.
    return re.sub(r"\boperator\s*(\(\s*\)|[^\s(]+)", "operator_", head)


def _classify(head):
    """'function' (with its name), 'container' (namespace, class, extern block: may hold
    functions), or 'data' (an initializer, an enum body: holds none)."""
    flat = _strip_template(" ".join(head.split()))
    top = _top_level(_strip_operator(flat))
    lam = _LAMBDA.search(top)
    if lam and "=" in top:
        return "function", lam.group(1)
    if "=" in top.replace("==", "").replace("!=", "").replace("<=", "").replace(">=", ""):
        return "data", None
    init = _CTOR_INIT.search(top)
    if init:
        top = top[: init.start() + 1]  # a constructor: its parameters end where `:` begins
    close = top.rfind(")")
    if close >= 0 and _AFTER_PARAMS.match(top[close + 1:]):
        m = _NAME.search(top[: top.find("(")])
        name = re.sub(r"\s+", "", m.group(1)) if m else "?"
        if name.split("::")[-1] in ("if", "for", "while", "switch", "catch", "return"):
            return "data", None
        op = re.search(r"\boperator\s*(\(\s*\)|[^\s(]+)", flat)
        return "function", name.replace("operator_", "operator" + (op.group(1) if op else ""))
    if _CONTAINER.search(top) or re.search(r"\bextern\b", top):
        return "container", None
    return "data", None


def functions(text):
    """The functions defined in `text` at namespace or class scope (a lambda or local class inside
    a function counts towards that function), in source order."""
    code, _ = split_cxx(text)
    found = []
    stack = []  # each open brace: (kind, name, index); kind: function/container/data/inner/member
    head_start = 0  # where the declaration before the next brace at container scope begins
    for i, ch in enumerate(code):
        enclosing = stack[-1][0] if stack else "container"
        if ch == "{":
            if enclosing != "container":
                stack.append(("inner", None, i))
                continue
            head = code[head_start:i]
            kind, name = _classify(head)
            if kind == "function" and _ctor_init(head) and re.search(r"[\w>]\s*$", head):
                # `Foo() : a_{1}`: this brace opens a member's initializer, not the body.
                stack.append(("member", None, i))
                continue
            stack.append((kind, name, i))
            head_start = i + 1
        elif ch == "}":
            if not stack:
                raise ValueError(f"line {line_of(code, i)}: '}}' closes nothing")
            kind, name, start = stack.pop()
            if kind == "function":
                found.append(Function(name, line_of(code, start), line_of(code, i)))
            if kind != "member" and kind != "inner":
                head_start = i + 1
        elif ch == ";" and enclosing == "container":
            head_start = i + 1
    if stack:
        raise ValueError(f"line {line_of(code, stack[-1][2])}: '{{' never closed")
    return found


def _ctor_init(head):
    return _CTOR_INIT.search(_top_level(_strip_operator(" ".join(head.split())))) is not None
