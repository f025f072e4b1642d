"""CompiledFunction: compiled on first call, and the eager function where compiling fails."""

import logging

import torch

from armaware_ros.compiled import SHORT_VECTORS, CompiledFunction


def test_compiled_function_gives_the_function_value():
    f = CompiledFunction(lambda x: torch.sin(x) * 2.0 + 1.0, "a test function")
    x = torch.linspace(0.0, 1.0, 7, dtype=torch.float64)
    assert torch.allclose(f(x), torch.sin(x) * 2.0 + 1.0, atol=1e-12)
    assert f.compiled and not f.failed


def test_inductor_options_reach_the_compiler_and_keep_the_value(monkeypatch):
    seen = []
    real_compile = torch.compile

    def recording_compile(fn, dynamic=None, options=None):
        seen.append(options)
        return real_compile(fn, dynamic=dynamic, options=options)

    monkeypatch.setattr(torch, "compile", recording_compile)
    f = CompiledFunction(lambda x: torch.atan2(x, 1.0 + x * x) * 3.0, "a test function", options=SHORT_VECTORS)
    x = torch.linspace(-1.0, 1.0, 37, dtype=torch.float64)
    assert torch.allclose(f(x), torch.atan2(x, 1.0 + x * x) * 3.0, atol=1e-12)
    assert f.compiled and seen == [SHORT_VECTORS]


def test_failed_compilation_warns_once_and_calls_the_eager_function(monkeypatch, caplog):
    def failing_compile(fn, dynamic=None, options=None):
        def run(*args, **kwargs):
            raise RuntimeError("no C++ compiler")
        return run

    monkeypatch.setattr(torch, "compile", failing_compile)
    calls = []

    def eager(x):
        calls.append(x)
        return x + 1.0

    f = CompiledFunction(lambda x: x * 100.0, "a test function", eager=eager)
    with caplog.at_level(logging.WARNING, logger="armaware_ros.compiled"):
        assert f(torch.tensor(1.0)) == 2.0
        assert f(torch.tensor(2.0)) == 3.0
    assert f.failed and not f.compiled and len(calls) == 2
    warnings = [r for r in caplog.records if "compiling a test function failed" in r.getMessage()]
    assert len(warnings) == 1 and "no C++ compiler" in warnings[0].getMessage()


def test_a_function_first_called_inside_another_compiled_one_is_compiled_for_eager_calls():
    """The first call inside an enclosing torch.compile'd function is traced into that graph;
    it must not leave the plain function behind for the calls from eager code (it once did:
    the clearance kernel then ran uncompiled, 2x slower, whenever the compiled constraint
    evaluation called it first)."""
    compiled_calls = []

    def fn(x):
        compiled_calls.append(torch.compiler.is_compiling())  # True where dynamo runs the function
        return x * 2.0 + 1.0

    inner = CompiledFunction(fn, "an inner function")
    outer = torch.compile(lambda x: inner(x) - 1.0)
    x = torch.arange(4.0)
    assert torch.equal(outer(x), 2.0 * x)
    compiled_calls.clear()
    for _ in range(2):
        assert torch.equal(inner(x), 2.0 * x + 1.0)
    assert inner.compiled and compiled_calls == [True, True]
