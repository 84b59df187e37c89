"""Everything that runs: conversion, SITL, ground station, logs, scores, CLI."""
