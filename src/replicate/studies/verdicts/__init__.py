"""Verdicts over our own choices: every claim judged over readings x lock rules x plants."""
